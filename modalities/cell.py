"""The cell as sensing sees it: the board, the camera and robot mounts, the operator's place,
the object classes and groups, the place areas, the spoken vocabulary; and the readers of
those sections of the cell file.

Each layer owns its settings (``gesture:`` the refinery, ``snap:`` ``skills.snap.params``,
``dialogue:`` and ``feedback:`` ``trees.settings``, the simulated world ``app.sim``); the
whole file is assembled at the edge, ``app.cell.CellConfig.load``. Any problem is a
:class:`~modalities.schema.ConfigError` naming the file, the key and what was expected. All
lengths are metres, angles radians, times seconds; positions on the board are ``[x, y]`` in
the workplane frame (origin at the lower-left corner as the camera sees it).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from modalities.detection import DetectionFilterParams
from modalities.geometry.intrinsics import CAMERA_FRAME, CameraIntrinsics
from modalities.geometry.transform import RigidTransform, look_at
from modalities.operator import POLICY_KEYS, OperatorPolicyParams
from modalities.schema import ConfigError, Section
from modalities.settings import REQUIRED, Choice, Flag, Ints, Keys, Nested, Number, Numbers, Text, Texts

FloatArray = NDArray[np.float64]

COMMANDS = ("pick", "place", "give", "stop", "repeat")
MAX_OPENING_M = 0.08  # a Panda hand's fingers fully open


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
    reach_m: float = 0.78  # how far from the base's axis a top-down grasp reaches at the board

    def reaches(self, xy: tuple[float, float]) -> bool:
        """Whether a board point (workplane x, y) lies within ``reach_m`` of the base's axis."""
        x, y, _ = self.base_from_workplane.apply([xy[0], xy[1], 0.0]).tolist()
        return math.hypot(x, y) <= self.reach_m


@dataclass(frozen=True)
class OperatorBody:
    """Where the (simulated) operator stands and their body measures."""

    position: tuple[float, float]  # standing point, workplane frame
    shoulder_height: float  # above the board
    shoulder_width: float
    upper_arm: float
    forearm: float
    handedness: str  # right | left
    policy: OperatorPolicyParams  # who, of the people seen, is the operator (its position: the cell's)


@dataclass(frozen=True)
class ObjectClass:
    id: str
    names: tuple[str, ...]  # spoken names, the first is how the cell says it
    groups: tuple[str, ...]
    graspable: bool
    grasp_width_m: float
    grasp_force_n: float
    size_m: tuple[float, float, float] = (0.06, 0.02, 0.03)  # the simulated cell's box: length, width, height
    mass_kg: float = 0.1
    friction: float = 0.8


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


DIRECTIONS: dict[str, tuple[str, ...]] = {
    "left": ("left", "left one"),
    "right": ("right", "right one"),
    "near": ("near", "nearer", "closer", "near one", "front"),
    "far": ("far", "farther", "further", "far one", "back"),
}


@dataclass(frozen=True)
class Vocabulary:
    """Spoken phrases: per command, yes, no, filler words the parser ignores, and the
    directions that answer "the left or the right one?" (the operator's left and right)."""

    commands: MappingProxyType[str, tuple[str, ...]]
    yes: tuple[str, ...]
    no: tuple[str, ...]
    fillers: tuple[str, ...]
    directions: MappingProxyType[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType(DIRECTIONS))


class Catalogue(Protocol):
    """What every layer reads of a cell: its object classes, groups and place areas (the
    layers' own views below add what each needs besides)."""

    @property
    def classes(self) -> Mapping[str, ObjectClass]: ...
    @property
    def groups(self) -> Mapping[str, ObjectGroup]: ...
    @property
    def areas(self) -> Mapping[str, PlaceArea]: ...


class CellVocabulary(Catalogue, Protocol):
    """What speech reads of a cell: its commands and phrases, and the names of its classes,
    groups and areas."""

    @property
    def source(self) -> str: ...
    @property
    def vocabulary(self) -> Vocabulary: ...


def classes_of(classes: Mapping[str, ObjectClass], group: str) -> frozenset[str]:
    """The class ids a spoken class or group means: the class itself, or a group's classes."""
    if group in classes:
        return frozenset({group})
    return frozenset(c.id for c in classes.values() if group in c.groups)


# -- the sections' keys ---------------------------------------------------------------------
BOARD = Keys(
    "board", "The printed board the objects lie on, and its corner markers.",
    Numbers("size", REQUIRED, "along its lower and left edges, each at least 0.05", "m", n=2, min=0.05),
    Nested("markers", {}, "the ArUco markers centred on its corners (see `board.markers`)"),
)  # fmt: skip
MARKERS = Keys(
    "board.markers", "The ArUco markers centred on the board's corners.",
    Text("dictionary", "DICT_ARUCO_ORIGINAL", "an OpenCV ArUco dictionary"),
    Ints("ids", (100, 101, 102, 103), "four different ids: lower-left, upper-left, upper-right, lower-right", n=4),
    Number("size", 0.08, "a marker's side (at most half the board's shorter side)", "m", min=0.0,
           exclusive_min=True),
)  # fmt: skip
CAMERA = Keys(
    "camera", "The RGB-D camera.",
    Text("frame", CAMERA_FRAME, "the colour optical frame's name"),
    Nested("intrinsics", REQUIRED, "a flat RealSense-style mapping (`width`, `height`, `fx`, `fy`, `ppx`, `ppy`, "
           "`model`: `none`, `brown_conrady` / `plumb_bob`, `inverse_brown_conrady` or `modified_brown_conrady`, "
           "`coeffs`) or ROS `camera_info` YAML; a distortion must map the image one to one and give back each "
           "pixel of its border, undistorted and projected again, within 5 px (a k3 of 1e100 describes no lens)"),
    Number("depth_scale", 0.001, "metres per unit of the aligned 16-bit depth image", "m", min=1e-5, max=0.01),
    Nested("pose", REQUIRED, "where the simulated camera stands (see `camera.pose`; a real cell is calibrated "
           "instead, `python -m app calibrate`)"),
)  # fmt: skip
CAMERA_POSE = Keys(
    "camera.pose", "The camera in the workplane frame.",
    Numbers("position", REQUIRED, "where it is (within 10 m of the board's corner)", "m", n=3),
    Numbers("look_at", REQUIRED, "the point it looks at", "m", n=3),
)  # fmt: skip
ROBOT = Keys(
    "robot", "The robot and where its base is.",
    Text("base_frame", "panda_link0", "the robot base frame's name"),
    Nested("workplane_in_base", REQUIRED, "the workplane frame seen from the robot base (see "
           "`robot.workplane_in_base`)"),
    Number("reach", 0.78, "how far from the base's axis the arm reaches down to the board with a top-down grasp "
           "(a Panda's: 0.78); where the cell puts things down stays within it", "m", min=0.1, max=3.0),
)  # fmt: skip
TRANSFORM = Keys(
    "robot.workplane_in_base", "A rigid transform: a translation and exactly one of `rpy` or `quaternion_xyzw`.",
    Numbers("translation", REQUIRED, "[x, y, z]; the robot stands by the board, within 10 m of its origin", "m",
            n=3, min=-10.0, max=10.0),
    Numbers("rpy", None, "roll, pitch, yaw, radians", n=3, shown="(or `quaternion_xyzw`)"),
    Numbers("quaternion_xyzw", None, "a unit quaternion", n=4, shown="(or `rpy`)"),
)  # fmt: skip
OPERATOR = Keys(
    "operator", "Where the operator stands, who counts as the operator, and the simulated operator's body.",
    Numbers("position", REQUIRED, "where the operator stands (workplane frame; off the board, within 2 m of it)",
            "m", n=2),
    *POLICY_KEYS,
    Number("shoulder_height", REQUIRED, "the simulated operator's shoulders above the board", "m", min=0.1, max=2.0),
    Number("shoulder_width", 0.38, "... their shoulder width", "m", min=0.1, max=1.0),
    Number("upper_arm", 0.30, "... their upper arm", "m", min=0.1, max=1.0),
    Number("forearm", 0.28, "... their forearm", "m", min=0.1, max=1.0),
    Choice("handedness", "right", "their dominant arm (the uncalibrated spread's, see `snap.uncalibrated`)",
           choices=("right", "left")),
    Text("calibration", None, "an operator file of `python -m app calibrate operator` (relative to the cell "
         "file): gesture points corrected per arm, the posterior's spread measured", shown="none"),
)  # fmt: skip
GROUP = Keys(
    "groups[]", "A group a class may belong to (\"bolts\").",
    Text("id", REQUIRED, "snake_case"),
    Texts("names", REQUIRED, "the spoken names (the first is how the cell says it)"),
)  # fmt: skip
CLASS = Keys(
    "classes[]", "An object class.",
    Text("id", REQUIRED, "snake_case"),
    Texts("names", REQUIRED, "the spoken names (the first is how the cell says it)"),
    Texts("groups", (), "ids of `groups` it belongs to", shown="none"),
    Flag("graspable", True, "`false` (a bolt hole, a target): never sent to the robot, \"I cannot pick the bolt "
         "hole.\""),
    Number("grasp_width", 0.02, "the gripper's width, with each pick and give goal", "m", min=0.0, max=0.08),
    Number("grasp_force", 20.0, "the gripper's force, with each pick and give goal", "N", min=0.0, max=140.0),
    Numbers("size", None, "the simulated cell's box of it: [length along the board's x, width across the "
            "gripper's fingers, height]", "m", n=3, min=0.002, shown="[0.06, grasp_width, 0.03]"),
    Number("mass", 0.1, "its mass in the simulated cell", "kg", min=0.001, max=3.0),
    Number("friction", 0.8, "its friction coefficient in the simulated cell (with the board and the fingers)",
           min=0.05, max=2.0),
)  # fmt: skip
AREA = Keys(
    "areas[]", "An axis-aligned place area, wholly on the board, overlapping no other.",
    Text("id", REQUIRED, "snake_case"),
    Texts("names", REQUIRED, "the spoken names"),
    Numbers("center", REQUIRED, "workplane [x, y]", "m", n=2),
    Numbers("size", REQUIRED, "[width, depth], each at least 0.02", "m", n=2),
)  # fmt: skip
VOCABULARY = Keys(
    "vocabulary", "What the cell understands besides the names of classes, groups and areas.",
    Nested("commands", REQUIRED, "the phrases of each command (see `vocabulary.commands`)"),
    Texts("yes", REQUIRED, "phrases that answer a question yes"),
    Texts("no", REQUIRED, "... no"),
    Texts("fillers", (), "words the parser skips (any other word that is no phrase makes it refuse the utterance)",
          shown="none"),
    Nested("directions", {}, "what answers \"The left or the right big bolt?\" (see `vocabulary.directions`)"),
)  # fmt: skip
VOCABULARY_DIRECTIONS = Keys(
    "vocabulary.directions", "What answers \"The left or the right big bolt?\" (the operator's left and right; a "
    "direction that is also an area's name stays that area in a command).",
    *(Texts(d, phrases, f"phrases meaning {d}") for d, phrases in DIRECTIONS.items()),
)  # fmt: skip
VOCABULARY_COMMANDS = Keys(
    "vocabulary.commands", "The phrases of each command (one phrase never means two things).",
    *(Texts(c, REQUIRED, f"phrases meaning {c}") for c in COMMANDS),
)  # fmt: skip


# -- readers of the sections --------------------------------------------------------------
MAX_BOARD_M = 5.0  # a table-top workplane; 1e6 m is a typo


def read_xy(s: Section, key: str, default: Any = ...) -> tuple[float, float]:
    v = s.numbers(key, 2) if default is ... else s.numbers(key, 2, default)
    return v[0], v[1]


def read_aruco_dictionary(s: Section, key: str, default: str) -> tuple[str, int]:
    """An OpenCV ArUco dictionary name (``DICT_4X4_50``...) and how many markers it has."""
    import cv2

    name = s.text(key, default)
    if not (name.startswith("DICT_") and hasattr(cv2.aruco, name)):
        known = sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_"))
        raise s.error(key, f"an OpenCV ArUco dictionary ({', '.join(known[:6])}, ...)", name)
    return name, int(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name)).bytesList.shape[0])


def read_board(s: Section) -> Board:
    s.known(*BOARD.names())
    size = BOARD.read(s, "size")
    if max(size) > MAX_BOARD_M:
        raise s.error("size", f"a board at most {MAX_BOARD_M} m a side", list(size))
    m = BOARD.read(s, "markers")
    m.known(*MARKERS.names())
    dictionary, count = read_aruco_dictionary(m, "dictionary", MARKERS.default("dictionary"))
    ids = m.raw("ids", list(MARKERS.default("ids")))
    if not (isinstance(ids, list) and len(ids) == 4 and all(isinstance(i, int) and i >= 0 for i in ids)):
        raise m.error("ids", "4 marker ids (lower-left, upper-left, upper-right, lower-right)", ids)
    if len(set(ids)) != 4:
        raise m.error("ids", "4 different marker ids", ids)
    if max(ids) >= count:
        raise m.error("ids", f"marker ids of {dictionary} (0 to {count - 1})", ids)
    return Board(
        (size[0], size[1]),
        dictionary,
        (ids[0], ids[1], ids[2], ids[3]),
        MARKERS.read(m, "size", max=min(size) / 2),  # centred on the corners
    )


def _transform(s: Section) -> RigidTransform:
    s.known(*TRANSFORM.names())
    translation = TRANSFORM.read(s, "translation")
    has_q, has_rpy = "quaternion_xyzw" in s, "rpy" in s
    if has_q == has_rpy:
        raise s.error("rpy", "exactly one of rpy (radians) or quaternion_xyzw")
    try:
        if has_q:
            t = RigidTransform.from_quaternion(translation, TRANSFORM.read(s, "quaternion_xyzw", REQUIRED))
        else:
            t = RigidTransform.from_rpy(translation, TRANSFORM.read(s, "rpy", REQUIRED))
    except ValueError as exc:
        raise ConfigError(s.source, s.path, f"a valid transform ({exc})", at=s.where()) from exc
    return t


def read_camera(s: Section) -> CameraMount:
    s.known(*CAMERA.names())
    frame = CAMERA.read(s, "frame")
    intrinsics = CameraIntrinsics.from_section(CAMERA.read(s, "intrinsics"))
    # metres per depth unit: 16-bit depth images hold 1e-5 (10 um) to 0.01 (1 cm) per unit
    depth_scale = CAMERA.read(s, "depth_scale")
    pose = CAMERA.read(s, "pose")
    pose.known(*CAMERA_POSE.names())
    position, target = CAMERA_POSE.read(pose, "position"), CAMERA_POSE.read(pose, "look_at")
    for key, xyz in (("position", position), ("look_at", target)):
        if max(abs(v) for v in xyz) > MAX_CAMERA_DISTANCE_M:  # a camera watching a table from another room
            raise pose.error(key, f"a point within {MAX_CAMERA_DISTANCE_M} m of the board's corner", list(xyz))
    try:
        workplane_from_camera = look_at(position, target)
    except ValueError as exc:
        raise ConfigError(pose.source, pose.path, f"a camera pose ({exc})", at=pose.where()) from exc
    return CameraMount(frame, intrinsics, depth_scale, workplane_from_camera)


def check_camera_sees_board(s: Section, camera: CameraMount, board: Board) -> None:
    """The (simulated) camera's pose must show the whole board: every corner in front of it
    and inside its image."""
    k = camera.intrinsics
    corners = camera.camera_from_workplane.apply(board.corners_workplane)
    pixels = k.project(corners)
    for name, p, uv in zip(("lower-left", "upper-left", "upper-right", "lower-right"), corners, pixels, strict=True):
        if not (p[2] > 0 and 0 <= uv[0] < k.width and 0 <= uv[1] < k.height):
            far = not (abs(uv[0]) < 1e6 and abs(uv[1]) < 1e6)
            where = "behind the camera" if p[2] <= 0 else "far outside the image" if far else \
                f"at pixel ({uv[0]:.0f}, {uv[1]:.0f})"  # fmt: skip
            raise s.error("pose", f"a pose from which the camera sees the whole board (its {name} corner is "
                          f"{where}, the image is {k.width}x{k.height})")  # fmt: skip


def check_bounds_meet_board(s: Section, detection: DetectionFilterParams, robot: RobotMount, board: Board) -> None:
    """The detection filter's workspace bounds (robot base frame) must overlap the board, or
    no object on it could ever be a target."""
    xy = robot.base_from_workplane.apply(board.corners_workplane)[:, :2]
    (x0, y0), (x1, y1) = xy.min(axis=0), xy.max(axis=0)
    (bx0, bx1), (by0, by1) = detection.x_range_m, detection.y_range_m
    if bx1 < x0 or bx0 > x1 or by1 < y0 or by0 > y1:
        raise s.error("x_range", f"bounds that overlap the board (it spans x [{x0:.2f}, {x1:.2f}] and "
                      f"y [{y0:.2f}, {y1:.2f}] m in the robot base frame)", [list(detection.x_range_m),
                      list(detection.y_range_m)])  # fmt: skip


def read_robot(s: Section) -> RobotMount:
    s.known(*ROBOT.names())
    return RobotMount(ROBOT.read(s, "base_frame"), _transform(ROBOT.read(s, "workplane_in_base")),
                      ROBOT.read(s, "reach"))  # fmt: skip


def read_operator(s: Section) -> OperatorBody:
    """The body and the policy (the ``calibration`` key is the caller's: ``read_calibration``)."""
    s.known(*OPERATOR.names())
    x, y = OPERATOR.read(s, "position")
    height, width, upper_arm, forearm, handedness = (
        OPERATOR.read(s, k) for k in ("shoulder_height", "shoulder_width", "upper_arm", "forearm", "handedness")
    )
    return OperatorBody((x, y), height, width, upper_arm, forearm, handedness, OperatorPolicyParams.read(s, (x, y)))


MAX_CAMERA_DISTANCE_M = 10.0
OPERATOR_REACH_M = 2.0  # an operator pointing at the board stands at most this far from its edge


def check_operator_near_board(s: Section, body: OperatorBody, board: Board) -> None:
    """The operator stands where they can point at the board: within ``OPERATOR_REACH_M``
    of it (``operator.position``)."""
    (x, y), (w, h) = body.position, board.size
    off = math.hypot(max(0.0, -x, x - w), max(0.0, -y, y - h))
    if off > OPERATOR_REACH_M:
        raise s.error("position", f"a place within {OPERATOR_REACH_M} m of the {w} x {h} m board", list(body.position))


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


def read_group(s: Section) -> ObjectGroup:
    s.known(*GROUP.names())
    return ObjectGroup(_ident(s), _names(s))


def read_class(s: Section, groups: dict[str, ObjectGroup]) -> ObjectClass:
    s.known(*CLASS.names())
    cid = _ident(s)
    member_of = tuple(CLASS.read(s, "groups"))
    for g in member_of:
        if g not in groups:
            raise s.error("groups", f"ids of groups defined under 'groups' ({', '.join(groups)})", g)
    graspable, width, force = (CLASS.read(s, k) for k in ("graspable", "grasp_width", "grasp_force"))
    size = CLASS.read(s, "size")
    size = (0.06, width, 0.03) if size is None else tuple(size)
    if graspable and size[1] > MAX_OPENING_M:
        raise s.error("size", f"a width of at most {MAX_OPENING_M} m, the gripper's opening, for a graspable class",
                      size[1])  # fmt: skip
    return ObjectClass(cid, _names(s), member_of, graspable, width, force, size, CLASS.read(s, "mass"),
                       CLASS.read(s, "friction"))  # fmt: skip


def read_area(s: Section, board: Board) -> PlaceArea:
    """An area ``{id, names, center, size}``, all of it on the board."""
    s.known(*AREA.names())
    a = PlaceArea(_ident(s), _names(s), read_xy(s, "center"), read_xy(s, "size"))
    check_area(s, a, board)
    return a


MIN_AREA_SIDE_M = 0.02


def check_areas_apart(top: Section, key: str, areas: Sequence[PlaceArea]) -> None:
    """No two place areas overlap: a spot in both would be placed in either."""
    for j, b in enumerate(areas):
        for a in areas[:j]:
            if all(abs(a.center[k] - b.center[k]) < (a.size[k] + b.size[k]) / 2 for k in (0, 1)):
                raise ConfigError(top.source, f"{top.key(key)}[{j}]", f"an area not overlapping {a.id}", b.id,
                                  at=top.where(key))  # fmt: skip


def check_area(s: Section, a: PlaceArea, board: Board) -> None:
    """A positive size, and all of the area on the board (not only its centre)."""
    if min(a.size) < MIN_AREA_SIDE_M:
        raise s.error("size", f"a [width, depth] of at least {MIN_AREA_SIDE_M} m each (room for an object)",
                      list(a.size))  # fmt: skip
    (x, y), (w, d) = a.center, a.size
    bw, bh = board.size
    if not (x - w / 2 >= 0 and x + w / 2 <= bw and y - d / 2 >= 0 and y + d / 2 <= bh):
        raise s.error("center", f"an area lying on the {bw} x {bh} m board (centre +- half its size)", [x, y])


def unique(top: Section, key: str, items: list[Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for i, item in enumerate(items):
        if item.id in out:
            listed = top.data.get(key)
            at = getattr(listed[i], "marks", {}).get("id") if isinstance(listed, list) and i < len(listed) else None
            raise ConfigError(top.source, f"{key}[{i}].id", "an id not used before", item.id, at=at)
        out[item.id] = item
    return out


def _phrases(s: Section, key: str) -> tuple[str, ...]:
    phrases = tuple(" ".join(p.lower().split()) for p in s.texts(key))
    if not phrases:
        raise s.error(key, "at least one phrase", [])
    return phrases


def read_vocabulary(s: Section) -> Vocabulary:
    s.known(*VOCABULARY.names())
    c = VOCABULARY.read(s, "commands")
    c.known(*VOCABULARY_COMMANDS.names())
    commands = {cmd: _phrases(c, cmd) for cmd in COMMANDS}
    v = Vocabulary(
        MappingProxyType(commands),
        _phrases(s, "yes"),
        _phrases(s, "no"),
        tuple(" ".join(p.lower().split()) for p in s.texts("fillers", [])),
        MappingProxyType(_directions(s)),
    )
    return v


def _directions(s: Section) -> dict[str, tuple[str, ...]]:
    d = VOCABULARY.read(s, "directions")
    d.known(*VOCABULARY_DIRECTIONS.names())
    return {name: _phrases(d, name) if name in d else VOCABULARY_DIRECTIONS.default(name) for name in DIRECTIONS}


def check_spoken_names(
    top: Section,
    classes: Mapping[str, ObjectClass],
    groups: Mapping[str, ObjectGroup],
    areas: Mapping[str, PlaceArea],
    vocabulary: Vocabulary,
    areas_key: str = "areas",
) -> None:
    """One phrase must not mean two things (a class and an area, two commands...); the
    areas are named under ``areas_key`` in the file (a scenario's: ``world.areas``)."""
    meaning: dict[str, str] = {}
    entries: list[tuple[str, Iterable[str]]] = []
    entries += [(f"vocabulary.commands.{k}", v) for k, v in vocabulary.commands.items()]
    entries += [("vocabulary.yes", vocabulary.yes), ("vocabulary.no", vocabulary.no)]
    entries += [(f"classes.{c.id}.names", c.names) for c in classes.values()]
    entries += [(f"groups.{g.id}.names", g.names) for g in groups.values()]
    entries += [(f"{areas_key}.{a.id}.names", a.names) for a in areas.values()]
    entries += [("vocabulary.fillers", vocabulary.fillers)]  # skipped words: never a word that means something
    for key, phrases in entries:
        for phrase in phrases:
            if phrase in meaning and meaning[phrase] != key:
                raise ConfigError(top.source, key, f"phrases not already used by {meaning[phrase]}", phrase)
            meaning[phrase] = key
