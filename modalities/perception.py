"""``perception:`` in the cell configuration: which pose estimator and which object detector a
live cell runs, and the factories that build them.

```yaml
perception:
  pose: {estimator: blazepose, threads: 2}
  # or {estimator: onnx, model: models/rtmpose-m.onnx, head: simcc, input_size: [192, 256]}
  objects: {detector: none}
  # or {detector: aruco, dictionary: DICT_4X4_50, markers: {10: big_bolt, 11: small_bolt}}
  # or {detector: yolo, model: models/bolts.onnx, layout: yolov8, classes: {bolt_big: big_bolt}}
  detect_every: 5        # frames between two detector runs
```

Model paths are relative to the cell file's folder.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path

from modalities.cell import read_aruco_dictionary
from modalities.detectors import ObjectDetector
from modalities.detectors.yolo import LAYOUTS, YoloConfig
from modalities.pose import PoseEstimator
from modalities.pose.onnx_pose import HEADS, OnnxPoseConfig
from modalities.schema import Section
from modalities.settings import REQUIRED, Choice, Integer, Keys, Nested, Number, Numbers, Text, Texts

ESTIMATORS, DETECTORS = ("blazepose", "onnx"), ("none", "aruco", "yolo")
PERCEPTION = Keys(
    "perception", "The pose estimator and object detector of a live cell (the simulated cell models them, "
    "and runs on their schedule: `detect_every` and `pose.bystander_every`).",
    Nested("pose", {}, "the pose estimator (see `perception.pose`, by `estimator`)"),
    Nested("objects", {}, "the object detector (see `perception.objects`, by `detector`)"),
    Integer("detect_every", 5, "camera frames between two detector runs", min=1),
)  # fmt: skip
_ESTIMATOR = Choice("estimator", "blazepose", "which estimator", choices=ESTIMATORS)
_THREADS = Integer("threads", 2, "onnxruntime's threads", min=1)
_SCORE = Number("score_threshold", 0.5, "detections less sure than this are dropped", min=0.0, max=1.0)
_INPUT_SIZE = Numbers("input_size", None, "the model's input [width, height] (default: read from the model)",
                      "px", n=2, min=1, shown="the model's")  # fmt: skip
BLAZEPOSE = Keys(
    "perception.pose (estimator: blazepose)", "BlazePose (MediaPipe's models, run on onnxruntime): it tracks "
    "up to `max_people` people, each with a track id.",
    _ESTIMATOR, _THREADS,
    Number("min_detection", 0.5, "the person detector's score a new person needs", min=0.0, max=1.0),
    Number("min_presence", 0.5, "the landmark model's presence a tracked person keeps", min=0.0, max=1.0),
    Integer("max_people", 3, "people tracked at once (the operator policy chooses among them)", min=1, max=10),
    Integer("redetect_every", 10, "frames between looks for newcomers while fewer are tracked", min=1),
    Integer("bystander_every", 3, "frames between two landmark passes of a person who is not the operator (the "
            "operator's run on every frame; 1: everyone's; the simulated cell shows people so too)", min=1),
)  # fmt: skip
ONNX_POSE = Keys(
    "perception.pose (estimator: onnx)", "A 2-D pose model of your own, in ONNX.",
    _ESTIMATOR,
    Text("model", REQUIRED, "the model file, relative to the cell file"),
    Choice("head", REQUIRED, "its output", choices=HEADS),
    _INPUT_SIZE,
    Number("simcc_split", OnnxPoseConfig.simcc_split, "SimCC's bins per pixel", min=0.0, exclusive_min=True),
    _SCORE, _THREADS,
)  # fmt: skip
_DETECTOR = Choice("detector", "none", "which detector (`none`: no objects are detected)", choices=DETECTORS)
ARUCO_OBJECTS = Keys(
    "perception.objects (detector: aruco)", "Objects tagged with ArUco markers.",
    _DETECTOR,
    Text("dictionary", "DICT_4X4_50", "an OpenCV ArUco dictionary"),
    Nested("markers", REQUIRED, "marker id -> class id"),
)  # fmt: skip
YOLO_OBJECTS = Keys(
    "perception.objects (detector: yolo)", "A YOLO object detector of your own, in ONNX.",
    _DETECTOR,
    Text("model", REQUIRED, "the model file, relative to the cell file"),
    Choice("layout", REQUIRED, "its output layout", choices=LAYOUTS),
    Nested("classes", REQUIRED, "model label -> class id"),
    Texts("names", (), "the model's labels in output order (when the model does not name them)", shown="none"),
    _INPUT_SIZE, _SCORE,
    Number("iou_threshold", YoloConfig.iou_threshold, "non-maximum suppression's overlap", min=0.0, max=1.0),
)  # fmt: skip


@dataclass(frozen=True)
class BlazePoseConfig:
    """``perception.pose`` with ``estimator: blazepose``; ``max_people``: how many people are
    tracked (the operator policy chooses among them), ``redetect_every``: frames between
    looks for newcomers while fewer are tracked, ``bystander_every``: frames between two
    landmark passes of someone who is not the operator (:mod:`modalities.pose.schedule`)."""

    threads: int = BLAZEPOSE.default("threads")
    min_detection: float = BLAZEPOSE.default("min_detection")
    min_presence: float = BLAZEPOSE.default("min_presence")
    max_people: int = BLAZEPOSE.default("max_people")
    redetect_every: int = BLAZEPOSE.default("redetect_every")
    bystander_every: int = BLAZEPOSE.default("bystander_every")


@dataclass(frozen=True)
class ArucoObjectsConfig:
    markers: dict[int, str]
    dictionary: str = ARUCO_OBJECTS.default("dictionary")


@dataclass(frozen=True)
class PerceptionConfig:
    pose: BlazePoseConfig | OnnxPoseConfig = field(default_factory=BlazePoseConfig)
    objects: ArucoObjectsConfig | YoloConfig | None = None
    detect_every: int = PERCEPTION.default("detect_every")

    @staticmethod
    def from_section(s: Section, classes: Collection[str], folder: Path) -> PerceptionConfig:
        s.known(*PERCEPTION.names())
        return PerceptionConfig(_pose(PERCEPTION.read(s, "pose"), folder),
                                _objects(PERCEPTION.read(s, "objects"), classes, folder),
                                PERCEPTION.read(s, "detect_every"))  # fmt: skip


def _size(s: Section) -> tuple[int, int] | None:
    if "input_size" not in s:
        return None
    w, h = _INPUT_SIZE.read(s)
    return int(w), int(h)


def _pose(s: Section, folder: Path) -> BlazePoseConfig | OnnxPoseConfig:
    pose: BlazePoseConfig | OnnxPoseConfig
    if _ESTIMATOR.read(s) == "blazepose":
        s.known(*BLAZEPOSE.names())
        pose = BlazePoseConfig(*(BLAZEPOSE.read(s, k) for k in ("threads", "min_detection", "min_presence",
                                                                 "max_people", "redetect_every",
                                                                 "bystander_every")))  # fmt: skip
    else:
        s.known(*ONNX_POSE.names())
        pose = OnnxPoseConfig(
            folder / ONNX_POSE.read(s, "model"), ONNX_POSE.read(s, "head"), _size(s),
            simcc_split=ONNX_POSE.read(s, "simcc_split"), score_threshold=ONNX_POSE.read(s, "score_threshold"),
            threads=ONNX_POSE.read(s, "threads"),
        )  # fmt: skip
    return pose


def _classes(s: Section, name: str, classes: Collection[str], keys_are_ids: bool) -> dict[str, str]:
    out = {}
    for key, value in s.section(name).items():
        if (keys_are_ids and not key.isdigit()) or not isinstance(value, str) or value not in classes:
            what = "marker id" if keys_are_ids else "model label"
            raise s.error(f"{name}.{key}", f"{what} -> a class of the cell ({', '.join(classes)})", value)
        out[key] = value
    return out


def _objects(s: Section, classes: Collection[str], folder: Path) -> ArucoObjectsConfig | YoloConfig | None:
    kind = _DETECTOR.read(s)
    objects: ArucoObjectsConfig | YoloConfig | None = None
    s.known(*{"aruco": ARUCO_OBJECTS, "yolo": YOLO_OBJECTS}.get(kind, Keys.unregistered(_DETECTOR)).names())
    if kind == "aruco":
        markers = {int(k): v for k, v in _classes(s, "markers", classes, keys_are_ids=True).items()}
        dictionary, count = read_aruco_dictionary(s, "dictionary", ARUCO_OBJECTS.default("dictionary"))
        if markers and max(markers) >= count:
            raise s.error(f"markers.{max(markers)}", f"a marker id of {dictionary} (0 to {count - 1})", max(markers))
        objects = ArucoObjectsConfig(markers, dictionary)
    elif kind == "yolo":
        objects = YoloConfig(
            folder / YOLO_OBJECTS.read(s, "model"), YOLO_OBJECTS.read(s, "layout"),
            _classes(s, "classes", classes, False), tuple(YOLO_OBJECTS.read(s, "names")), _size(s),
            YOLO_OBJECTS.read(s, "score_threshold"), YOLO_OBJECTS.read(s, "iou_threshold"),
        )  # fmt: skip
    return objects


def bystander_every(config: BlazePoseConfig | OnnxPoseConfig) -> int:
    """Frames between two landmark passes of a person who is not the operator (an estimator
    that does not track people runs everyone on every frame)."""
    return config.bystander_every if isinstance(config, BlazePoseConfig) else 1


def build_pose(config: BlazePoseConfig | OnnxPoseConfig, models: Path | None = None) -> PoseEstimator:
    """The configured pose estimator (model files are checked now)."""
    if isinstance(config, BlazePoseConfig):
        from modalities.pose.blazepose import BlazePose

        return BlazePose(models, config.threads, config.min_detection, config.min_presence, config.max_people,
                         config.redetect_every, config.bystander_every)  # fmt: skip
    from modalities.pose.onnx_pose import OnnxPose, blazepose_person_boxes

    top_down = config.head in ("heatmap", "simcc")
    return OnnxPose(config, person_boxes=blazepose_person_boxes(models) if top_down else None)


def build_detector(config: ArucoObjectsConfig | YoloConfig | None) -> ObjectDetector | None:
    if config is None:
        return None
    if isinstance(config, ArucoObjectsConfig):
        from modalities.detectors.aruco_objects import ArucoObjectDetector

        return ArucoObjectDetector(config.markers, config.dictionary)
    from modalities.detectors.yolo import YoloDetector

    return YoloDetector(config)
