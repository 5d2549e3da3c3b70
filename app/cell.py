"""The cell file, assembled at the edge: each section is read by the layer that owns it.

``CellConfig.load`` reads ``config/cell.yaml`` (or a user's file) and validates all of it;
any problem is a :class:`~modalities.schema.ConfigError` naming the file, the key and what was
expected. The file's format is documented in ``config/README.md``.

===============  =====================================================================
section          read by
===============  =====================================================================
board, camera,   :mod:`modalities.cell` (the cell as sensing sees it; ``operator`` also
robot, operator  holds the operator policy, :mod:`modalities.operator`)
gesture          :class:`modalities.refinery.RefineryParams`
detection        :class:`modalities.detection.DetectionFilterParams`
perception       :class:`modalities.perception.PerceptionConfig`
groups, classes, :mod:`modalities.cell` (one phrase never means two things)
areas, vocabulary
snap             :class:`skills.snap.params.SnapParams`
speech           :class:`modalities.asr.settings.SpeechConfig`
dialogue,        :mod:`trees.settings`
feedback
objects          :class:`WorldObject` (what lies on the board when a simulated cell starts)
===============  =====================================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from modalities.asr.settings import SPEECH, SpeechConfig
from modalities.cell import (
    AREA,
    BOARD,
    CAMERA,
    CAMERA_POSE,
    CLASS,
    GROUP,
    MARKERS,
    OPERATOR,
    ROBOT,
    TRANSFORM,
    VOCABULARY,
    VOCABULARY_COMMANDS,
    VOCABULARY_DIRECTIONS,
    Board,
    CameraMount,
    ObjectClass,
    ObjectGroup,
    OperatorBody,
    PlaceArea,
    RobotMount,
    Vocabulary,
    check_areas_apart,
    check_bounds_meet_board,
    check_camera_sees_board,
    check_operator_near_board,
    check_spoken_names,
    read_area,
    read_board,
    read_camera,
    read_class,
    read_group,
    read_operator,
    read_robot,
    read_vocabulary,
    unique,
)
from modalities.detection import DETECTION, DetectionFilterParams
from modalities.perception import ARUCO_OBJECTS, BLAZEPOSE, ONNX_POSE, PERCEPTION, YOLO_OBJECTS, PerceptionConfig
from modalities.pointing_calibration import OperatorCalibration, read_calibration
from modalities.refinery import GESTURE, RefineryParams
from modalities.schema import Section, load_yaml
from modalities.settings import REQUIRED, Items, Keys, Nested, Numbers, Text
from skills.snap.params import SERVERS, SNAP, UNCALIBRATED, SnapParams
from trees.settings import DIALOGUE, FEEDBACK, DialogueParams, read_feedback


@dataclass(frozen=True)
class WorldObject:
    """An object on the board when the simulated cell starts (``objects:`` in the cell file,
    ``world.objects`` in a scenario): instance id, class, workplane (x, y)."""

    id: str
    class_id: str
    at: tuple[float, float]


OBJECT = Keys(
    "objects[]", "What lies on the board when the simulated cell starts (a scenario's `world.objects` replaces "
    "it).",
    Text("id", REQUIRED, "the instance id (`bb1`)"),
    Text("class", REQUIRED, "a class id of `classes`"),
    Numbers("at", REQUIRED, "workplane [x, y], on the board", "m", n=2),
)  # fmt: skip


def read_object(s: Section, classes: Mapping[str, ObjectClass], board_size: tuple[float, float]) -> WorldObject:
    s.known(*OBJECT.names())
    oid = OBJECT.read(s, "id")
    cls = OBJECT.read(s, "class")
    if cls not in classes:
        raise s.error("class", f"a class id defined under 'classes' ({', '.join(classes)})", cls)
    x, y = OBJECT.read(s, "at")
    if not (0 <= x <= board_size[0] and 0 <= y <= board_size[1]):
        raise s.error("at", f"a point on the {board_size[0]} x {board_size[1]} m board", [x, y])
    return WorldObject(oid, cls, (x, y))


@dataclass(frozen=True)
class CellConfig:
    """The whole cell: what each layer reads of it (``modalities.cell.CellVocabulary``,
    ``skills.snap.factory.SnapCell``, ``trees.ports.TreeCell``) and what the simulator and
    the command line need besides."""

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
    speech: SpeechConfig = field(default_factory=SpeechConfig)
    calibration: OperatorCalibration | None = None  # the operator's pointing (operator.calibration)

    @staticmethod
    def load(path: str | Path, text: str | None = None) -> CellConfig:
        """Read and validate a cell file (``text``: its text, already read; paths in it are
        still relative to ``path``'s folder).

        Raises:
            ConfigError: naming the file, the key and what was expected.
        """
        return _assemble(load_yaml(path, text))

    def phrase(self, key: str, **fields: Any) -> str:
        """A feedback phrase with its placeholders filled."""
        return self.feedback[key].format(**fields)


CELL = Keys(
    "", "The sections of a cell file.",
    Text("name", "cell", "free text"),
    Nested("board", REQUIRED, "the printed board"),
    Nested("camera", REQUIRED, "the RGB-D camera"),
    Nested("robot", REQUIRED, "the robot's base"),
    Nested("operator", REQUIRED, "where the operator stands, the operator policy, the simulated body"),
    Nested("gesture", {}, "the gesturing refinery"),
    Items("groups", (), "groups a class may belong to", shown="none"),
    Items("classes", REQUIRED, "the object classes"),
    Items("areas", REQUIRED, "the place areas"),
    Nested("snap", {}, "snap-to-target"),
    Nested("detection", {}, "the detection filter"),
    Nested("dialogue", {}, "how the decision layer talks"),
    Items("objects", (), "what lies on the board of the simulated cell", shown="none"),
    Nested("vocabulary", REQUIRED, "commands, yes, no, fillers, directions"),
    Nested("feedback", REQUIRED, "what the cell says"),
    Nested("perception", {}, "a live cell's pose estimator and object detector"),
    Nested("speech", {}, "the speech recogniser"),
)  # fmt: skip
CELL_KEYS = CELL.names()
# the key reference's sections, in the order config/README.md lists them (``python -m app keys``)
REFERENCE = (CELL, BOARD, MARKERS, CAMERA, CAMERA_POSE, ROBOT, TRANSFORM, OPERATOR, GESTURE, SNAP, SERVERS,
             UNCALIBRATED, DETECTION, DIALOGUE, FEEDBACK, GROUP, CLASS, AREA, OBJECT, VOCABULARY, VOCABULARY_COMMANDS,
             VOCABULARY_DIRECTIONS, PERCEPTION, BLAZEPOSE, ONNX_POSE, ARUCO_OBJECTS, YOLO_OBJECTS, SPEECH)  # fmt: skip


def _assemble(top: Section) -> CellConfig:
    top.known(*CELL_KEYS)  # a typo of a top-level key is named first, not what its absence causes
    name = CELL.read(top, "name")
    board = read_board(CELL.read(top, "board"))
    camera_section = CELL.read(top, "camera")
    camera = read_camera(camera_section)
    check_camera_sees_board(camera_section, camera, board)
    robot = read_robot(CELL.read(top, "robot"))
    operator_section = CELL.read(top, "operator")
    calibration = read_calibration(operator_section)
    operator = read_operator(operator_section)
    check_operator_near_board(operator_section, operator, board)
    gesture = RefineryParams.from_section(CELL.read(top, "gesture"))
    groups = unique(top, "groups", [read_group(s) for s in CELL.read(top, "groups")])
    classes = unique(top, "classes", [read_class(s, groups) for s in CELL.read(top, "classes")])
    areas = unique(top, "areas", [read_area(s, board) for s in CELL.read(top, "areas")])
    check_areas_apart(top, "areas", list(areas.values()))
    snap = SnapParams.from_section(CELL.read(top, "snap"))
    detection_section = CELL.read(top, "detection")
    detection = DetectionFilterParams.from_section(detection_section, classes)
    check_bounds_meet_board(detection_section, detection, robot, board)
    dialogue = DialogueParams.from_section(CELL.read(top, "dialogue"), board.size)
    objects = tuple(read_object(s, classes, board.size) for s in CELL.read(top, "objects"))
    unique(top, "objects", list(objects))
    vocabulary = read_vocabulary(CELL.read(top, "vocabulary"))
    check_spoken_names(top, classes, groups, areas, vocabulary)
    feedback = read_feedback(CELL.read(top, "feedback"))
    folder = Path(top.source).parent
    perception = PerceptionConfig.from_section(CELL.read(top, "perception"), classes, folder)
    speech = SpeechConfig.from_section(CELL.read(top, "speech"), folder)
    top.done()
    return CellConfig(
        top.source, name, board, camera, robot, operator, gesture, snap, detection, dialogue,
        MappingProxyType(classes), MappingProxyType(groups), MappingProxyType(areas), objects, vocabulary,
        MappingProxyType(feedback), perception, speech, calibration,
    )  # fmt: skip
