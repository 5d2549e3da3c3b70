"""The cell description: board, camera, robot, operator, objects, areas, vocabulary, phrases.

:func:`CellConfig.load` reads ``config/cell.yaml`` (or a user's file) and validates all of
it; any problem is a :class:`~modalities.schema.ConfigError` naming the file, the key and what
was expected. All lengths are metres, angles radians, times seconds; positions on the board
are ``[x, y]`` in the workplane frame (origin at the lower-left corner as the camera sees it).
"""

from __future__ import annotations

import string
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.detection import DetectionFilterParams
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.geometry.transform import RigidTransform, look_at
from modalities.operator import OperatorPolicyParams
from modalities.perception import PerceptionConfig
from modalities.refinery import RefineryParams
from modalities.schema import ConfigError, Section, load_yaml

FloatArray = NDArray[np.float64]

COMMANDS = ("pick", "place", "give", "stop", "repeat")

# Feedback phrase keys and the placeholders each may use.
FEEDBACK_FIELDS: dict[str, frozenset[str]] = {
    "stopped": frozenset(),
    "no_object_seen": frozenset(),
    "point_at_object": frozenset(),
    "i_see": frozenset({"objects"}),
    "point_at_area": frozenset(),
    "snapped_object": frozenset({"object"}),
    "snapped_group": frozenset({"group"}),
    "snapped_area": frozenset({"area"}),
    "confirm": frozenset(),
    "picking": frozenset({"object"}),
    "picked": frozenset({"object"}),
    "placing": frozenset({"object", "area"}),
    "placed": frozenset({"object", "area"}),
    "giving": frozenset({"object"}),
    "given": frozenset({"object"}),
    "holding_already": frozenset({"object"}),
    "nothing_held": frozenset(),
    "failed": frozenset({"reason"}),
    "not_understood": frozenset({"text"}),
    "queued": frozenset({"command", "current"}),
    "nothing_to_repeat": frozenset(),
    "cannot_grasp": frozenset({"object"}),
}
# Phrases a cell file may leave out (added after cell files were written): their default.
FEEDBACK_DEFAULTS = {"cannot_grasp": "I cannot pick the {object}."}


@dataclass(frozen=True)
class Board:
    """The printed board and its calibration markers (one at each corner, centred on it)."""

    size: tuple[float, float]  # (x along the lower edge, y along the left edge), metres
    marker_dictionary: str
    marker_ids: tuple[int, int, int, int]  # lower-left, upper-left, upper-right, lower-right
    marker_size_m: float

    @property
    def corners_workplane(self) -> FloatArray:
        """(4, 3) corners in the workplane frame, in the reference's order."""
        w, h = self.size
        return np.array([[0, 0, 0], [0, h, 0], [w, h, 0], [w, 0, 0]], dtype=np.float64)


@dataclass(frozen=True)
class CameraMount:
    """The camera: frame name, intrinsics, depth units, and its pose over the board."""

    frame: str
    intrinsics: CameraIntrinsics
    depth_scale_m: float
    workplane_from_camera: RigidTransform

    @property
    def camera_from_workplane(self) -> RigidTransform:
        return self.workplane_from_camera.inverse()


@dataclass(frozen=True)
class RobotMount:
    base_frame: str
    base_from_workplane: RigidTransform


@dataclass(frozen=True)
class OperatorBody:
    """Where the (simulated) operator stands and their body measures."""

    position: tuple[float, float]  # standing point, workplane frame
    shoulder_height: float  # above the board
    shoulder_width: float
    upper_arm: float
    forearm: float
    handedness: str  # right | left
    policy: OperatorPolicyParams | None = None  # who, of the people seen, is the operator


@dataclass(frozen=True)
class ObjectClass:
    id: str
    names: tuple[str, ...]  # spoken names, the first is how the cell says it
    groups: tuple[str, ...]
    graspable: bool
    grasp_width_m: float
    grasp_force_n: float


@dataclass(frozen=True)
class ObjectGroup:
    id: str
    names: tuple[str, ...]


@dataclass(frozen=True)
class PlaceArea:
    """An axis-aligned rectangle on the board (workplane frame)."""

    id: str
    names: tuple[str, ...]
    center: tuple[float, float]
    size: tuple[float, float]

    def contains(self, xy: Iterable[float]) -> bool:
        x, y = xy
        return abs(x - self.center[0]) <= self.size[0] / 2 and abs(y - self.center[1]) <= self.size[1] / 2


@dataclass(frozen=True)
class WorldObject:
    id: str
    class_id: str
    at: tuple[float, float]


@dataclass(frozen=True)
class Vocabulary:
    """Spoken phrases: per command, yes, no, and filler words the parser ignores."""

    commands: MappingProxyType[str, tuple[str, ...]]
    yes: tuple[str, ...]
    no: tuple[str, ...]
    fillers: tuple[str, ...]


SNAP_STRATEGIES = {"object": ("gesture_object", "speech_object"), "area": ("gesture_area", "speech_area")}
SNAP_POLICIES = ("first_valid", "best_within_window")


@dataclass(frozen=True)
class SnapParams:
    """``snap:`` in the cell configuration: the snap-to-target strategies and their dispatch.

    Attributes:
        samples: gesture points averaged for a selection (the paper: N = 15).
        radius_m: every sample must lie this close to their mean (the paper: 5 cm).
        max_object_distance_m: the nearest object must be this close to the mean.
        arm: ``right``, ``left`` or ``both`` (either arm may select).
        timeout_s: a selection not made by then is aborted.
        policy: ``first_valid`` (the first valid answer wins) or ``best_within_window``
            (answers within ``window_s`` of the first compete on confidence).
        servers: per target type (``object``, ``area``), the strategies asked in parallel.
    """

    samples: int = 15
    radius_m: float = 0.05
    max_object_distance_m: float = 0.10
    arm: str = "both"
    timeout_s: float = 20.0
    policy: str = "first_valid"
    window_s: float = 0.5
    servers: MappingProxyType[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType(SNAP_STRATEGIES))


@dataclass(frozen=True)
class DialogueParams:
    """``dialogue:`` in the cell configuration: how the decision layer talks.

    Attributes:
        prompt: ``list_objects`` ("I see: A, B and C. Which item...") or ``point``.
        confirm: ask "Confirm?" after a selection and wait for yes or no.
        confirm_timeout_s: no answer by then counts as no.
        default_place: where a held object goes when a pick needs the hand free (board x, y).
        tick_hz: how often the tree ticks.
    """

    prompt: str = "list_objects"
    confirm: bool = False
    confirm_timeout_s: float = 10.0
    default_place: tuple[float, float] = (0.4, 0.5)
    tick_hz: float = 10.0


@dataclass(frozen=True)
class CellConfig:
    source: str
    name: str
    board: Board
    camera: CameraMount
    robot: RobotMount
    operator: OperatorBody
    gesture: RefineryParams
    snap: SnapParams
    detection: DetectionFilterParams
    dialogue: DialogueParams
    classes: MappingProxyType[str, ObjectClass]
    groups: MappingProxyType[str, ObjectGroup]
    areas: MappingProxyType[str, PlaceArea]
    objects: tuple[WorldObject, ...]
    vocabulary: Vocabulary
    feedback: MappingProxyType[str, str]
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)

    @staticmethod
    def load(path: str | Path) -> CellConfig:
        """Read and validate a cell file.

        Raises:
            ConfigError: naming the file, the key and what was expected.
        """
        return _parse(load_yaml(path))

    def phrase(self, key: str, **fields: Any) -> str:
        """A feedback phrase with its placeholders filled."""
        return self.feedback[key].format(**fields)


def classes_of(classes: Mapping[str, ObjectClass], group: str) -> frozenset[str]:
    """The class ids a spoken class or group means: the class itself, or a group's classes."""
    if group in classes:
        return frozenset({group})
    return frozenset(c.id for c in classes.values() if group in c.groups)


# -- parsing ---------------------------------------------------------------------------------
def _parse(top: Section) -> CellConfig:
    name = top.text("name", "cell")
    board = _board(top.section("board"))
    camera = _camera(top.section("camera"))
    robot = _robot(top.section("robot"))
    operator = _operator(top.section("operator"))
    gesture = RefineryParams.from_section(top.section("gesture", {}))
    groups = _unique(top, "groups", [_group(s) for s in top.sections("groups", [])])
    classes = _unique(top, "classes", [_class(s, groups) for s in top.sections("classes")])
    areas = _unique(top, "areas", [_area(s, board) for s in top.sections("areas")])
    snap = _snap(top.section("snap", {}))
    detection = DetectionFilterParams.from_section(top.section("detection", {}), classes)
    dialogue = _dialogue(top.section("dialogue", {}), board)
    objects = tuple(_object(s, classes, board) for s in top.sections("objects", []))
    _unique(top, "objects", list(objects))
    vocabulary = _vocabulary(top.section("vocabulary"))
    _check_spoken_names(top, classes, groups, areas, vocabulary)
    feedback = _feedback(top.section("feedback"))
    perception = PerceptionConfig.from_section(top.section("perception", {}), classes, Path(top.source).parent)
    top.done()
    return CellConfig(
        top.source,
        name,
        board,
        camera,
        robot,
        operator,
        gesture,
        snap,
        detection,
        dialogue,
        MappingProxyType(classes),
        MappingProxyType(groups),
        MappingProxyType(areas),
        objects,
        vocabulary,
        MappingProxyType(feedback),
        perception,
    )


def _xy(s: Section, key: str, default: Any = ...) -> tuple[float, float]:
    v = s.numbers(key, 2) if default is ... else s.numbers(key, 2, default)
    return v[0], v[1]


def _board(s: Section) -> Board:
    size = s.numbers("size", 2, min=0.05)
    m = s.section("markers", {})
    ids = m.raw("ids", [100, 101, 102, 103])
    if not (isinstance(ids, list) and len(ids) == 4 and all(isinstance(i, int) and i >= 0 for i in ids)):
        raise m.error("ids", "4 marker ids (lower-left, upper-left, upper-right, lower-right)", ids)
    if len(set(ids)) != 4:
        raise m.error("ids", "4 different marker ids", ids)
    board = Board(
        (size[0], size[1]),
        m.text("dictionary", "DICT_ARUCO_ORIGINAL"),
        (ids[0], ids[1], ids[2], ids[3]),
        m.number("size", 0.08, min=0.0, exclusive_min=True),
    )
    m.done()
    s.done()
    return board


def _transform(s: Section) -> RigidTransform:
    translation = s.numbers("translation", 3)
    has_q, has_rpy = "quaternion_xyzw" in s, "rpy" in s
    if has_q == has_rpy:
        raise s.error("rpy", "exactly one of rpy (radians) or quaternion_xyzw")
    try:
        if has_q:
            t = RigidTransform.from_quaternion(translation, s.numbers("quaternion_xyzw", 4))
        else:
            t = RigidTransform.from_rpy(translation, s.numbers("rpy", 3))
    except ValueError as exc:
        raise ConfigError(s.source, s.path, f"a valid transform ({exc})") from exc
    s.done()
    return t


def _camera(s: Section) -> CameraMount:
    frame = s.text("frame", "camera_color_optical_frame")
    intrinsics = CameraIntrinsics.from_section(s.section("intrinsics"))
    depth_scale = s.number("depth_scale", 0.001, min=0.0, exclusive_min=True)
    pose = s.section("pose")
    position, target = pose.numbers("position", 3), pose.numbers("look_at", 3)
    try:
        workplane_from_camera = look_at(position, target)
    except ValueError as exc:
        raise ConfigError(pose.source, pose.path, f"a camera pose ({exc})") from exc
    pose.done()
    s.done()
    return CameraMount(frame, intrinsics, depth_scale, workplane_from_camera)


def _robot(s: Section) -> RobotMount:
    mount = RobotMount(s.text("base_frame", "panda_link0"), _transform(s.section("workplane_in_base")))
    s.done()
    return mount


def _operator(s: Section) -> OperatorBody:
    position = _xy(s, "position")
    body = OperatorBody(
        position,
        s.number("shoulder_height", min=0.1, max=2.0),
        s.number("shoulder_width", 0.38, min=0.1, max=1.0),
        s.number("upper_arm", 0.30, min=0.1, max=1.0),
        s.number("forearm", 0.28, min=0.1, max=1.0),
        s.text("handedness", "right", choices=("right", "left")),
        OperatorPolicyParams.read(s, position),
    )
    s.done()
    return body


def _snap(s: Section) -> SnapParams:
    servers_section = s.section("servers", {})
    servers = {}
    for target, known in SNAP_STRATEGIES.items():
        names = tuple(servers_section.texts(target, list(known)))
        for name in names:
            if name not in known:
                raise servers_section.error(target, f"strategies among {', '.join(known)}", name)
        if not names or len(set(names)) != len(names):
            raise servers_section.error(target, "at least one strategy, none twice", list(names))
        servers[target] = names
    servers_section.done()
    params = SnapParams(
        s.integer("samples", 15, min=1, max=1000),
        s.number("radius", 0.05, min=0.0, exclusive_min=True),
        s.number("max_object_distance", 0.10, min=0.0, exclusive_min=True),
        s.text("arm", "both", choices=("right", "left", "both")),
        s.number("timeout", 20.0, min=0.0, exclusive_min=True),
        s.text("policy", "first_valid", choices=SNAP_POLICIES),
        s.number("window", 0.5, min=0.0),
        MappingProxyType(servers),
    )
    s.done()
    return params


def _dialogue(s: Section, board: Board) -> DialogueParams:
    place = _xy(s, "default_place", [0.4, 0.5])
    if not (0 <= place[0] <= board.size[0] and 0 <= place[1] <= board.size[1]):
        raise s.error("default_place", f"a point on the {board.size[0]} x {board.size[1]} m board", list(place))
    params = DialogueParams(
        s.text("prompt", "list_objects", choices=("list_objects", "point")),
        s.boolean("confirm", False),
        s.number("confirm_timeout", 10.0, min=0.0, exclusive_min=True),
        place,
        s.number("tick_hz", 10.0, min=1.0, max=100.0),
    )
    s.done()
    return params


def _ident(s: Section, key: str = "id") -> str:
    value = s.text(key)
    if not value.isidentifier() or value != value.lower():
        raise s.error(key, "a snake_case id (lowercase letters, digits, _)", value)
    return value


def _names(s: Section) -> tuple[str, ...]:
    names = tuple(" ".join(n.lower().split()) for n in s.texts("names"))
    if not names:
        raise s.error("names", "at least one spoken name", [])
    return names


def _group(s: Section) -> ObjectGroup:
    g = ObjectGroup(_ident(s), _names(s))
    s.done()
    return g


def _class(s: Section, groups: dict[str, ObjectGroup]) -> ObjectClass:
    cid = _ident(s)
    member_of = tuple(s.texts("groups", []))
    for g in member_of:
        if g not in groups:
            raise s.error("groups", f"ids of groups defined under 'groups' ({', '.join(groups)})", g)
    c = ObjectClass(
        cid,
        _names(s),
        member_of,
        s.boolean("graspable", True),
        s.number("grasp_width", 0.02, min=0.0, max=0.08),
        s.number("grasp_force", 20.0, min=0.0, max=140.0),
    )
    s.done()
    return c


def _area(s: Section, board: Board) -> PlaceArea:
    a = PlaceArea(_ident(s), _names(s), _xy(s, "center"), _xy(s, "size"))
    if min(a.size) <= 0:
        raise s.error("size", "a positive [width, depth] in metres", list(a.size))
    if not (0 <= a.center[0] <= board.size[0] and 0 <= a.center[1] <= board.size[1]):
        raise s.error("center", f"a point on the {board.size[0]} x {board.size[1]} m board", list(a.center))
    s.done()
    return a


def _object(s: Section, classes: dict[str, ObjectClass], board: Board) -> WorldObject:
    oid = s.text("id")
    cls = s.text("class")
    if cls not in classes:
        raise s.error("class", f"a class id defined under 'classes' ({', '.join(classes)})", cls)
    at = _xy(s, "at")
    if not (0 <= at[0] <= board.size[0] and 0 <= at[1] <= board.size[1]):
        raise s.error("at", f"a point on the {board.size[0]} x {board.size[1]} m board", list(at))
    s.done()
    return WorldObject(oid, cls, at)


def _unique(top: Section, key: str, items: list[Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for i, item in enumerate(items):
        if item.id in out:
            raise ConfigError(top.source, f"{key}[{i}].id", "an id not used before", item.id)
        out[item.id] = item
    return out


def _phrases(s: Section, key: str) -> tuple[str, ...]:
    phrases = tuple(" ".join(p.lower().split()) for p in s.texts(key))
    if not phrases:
        raise s.error(key, "at least one phrase", [])
    return phrases


def _vocabulary(s: Section) -> Vocabulary:
    c = s.section("commands")
    commands = {cmd: _phrases(c, cmd) for cmd in COMMANDS}
    c.done()
    v = Vocabulary(
        MappingProxyType(commands),
        _phrases(s, "yes"),
        _phrases(s, "no"),
        tuple(" ".join(p.lower().split()) for p in s.texts("fillers", [])),
    )
    s.done()
    return v


def _check_spoken_names(
    top: Section,
    classes: dict[str, ObjectClass],
    groups: dict[str, ObjectGroup],
    areas: dict[str, PlaceArea],
    vocabulary: Vocabulary,
) -> None:
    """One phrase must not mean two things (a class and an area, two commands...)."""
    meaning: dict[str, str] = {}
    entries: list[tuple[str, Iterable[str]]] = []
    entries += [(f"vocabulary.commands.{k}", v) for k, v in vocabulary.commands.items()]
    entries += [("vocabulary.yes", vocabulary.yes), ("vocabulary.no", vocabulary.no)]
    entries += [(f"classes.{c.id}.names", c.names) for c in classes.values()]
    entries += [(f"groups.{g.id}.names", g.names) for g in groups.values()]
    entries += [(f"areas.{a.id}.names", a.names) for a in areas.values()]
    for key, phrases in entries:
        for phrase in phrases:
            if phrase in meaning and meaning[phrase] != key:
                raise ConfigError(top.source, key, f"phrases not already used by {meaning[phrase]}", phrase)
            meaning[phrase] = key


def _feedback(s: Section) -> dict[str, str]:
    out = {}
    for key, allowed in FEEDBACK_FIELDS.items():
        text = s.text(key, FEEDBACK_DEFAULTS[key]) if key in FEEDBACK_DEFAULTS else s.text(key)
        try:
            used = {f for _, f, _, _ in string.Formatter().parse(text) if f is not None}
        except ValueError as exc:
            raise s.error(key, f"a phrase with valid {{placeholders}} ({exc})", text) from exc
        bad = sorted(used - allowed)
        if bad:
            allowed_txt = ", ".join("{" + a + "}" for a in sorted(allowed)) or "no placeholders"
            raise s.error(key, f"a phrase using only {allowed_txt}", text)
        out[key] = text
    s.done()
    return out
