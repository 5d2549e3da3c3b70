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


@dataclass(frozen=True)
class BlazePoseConfig:
    """``perception.pose`` with ``estimator: blazepose``; ``max_people``: how many people are
    tracked (the operator policy chooses among them), ``redetect_every``: frames between
    looks for newcomers while fewer are tracked."""

    threads: int = 2
    min_detection: float = 0.5
    min_presence: float = 0.5
    max_people: int = 3
    redetect_every: int = 10


@dataclass(frozen=True)
class ArucoObjectsConfig:
    markers: dict[int, str]
    dictionary: str = "DICT_4X4_50"


@dataclass(frozen=True)
class PerceptionConfig:
    pose: BlazePoseConfig | OnnxPoseConfig = field(default_factory=BlazePoseConfig)
    objects: ArucoObjectsConfig | YoloConfig | None = None
    detect_every: int = 5

    @staticmethod
    def from_section(s: Section, classes: Collection[str], folder: Path) -> PerceptionConfig:
        config = PerceptionConfig(_pose(s.section("pose", {}), folder),
                                  _objects(s.section("objects", {}), classes, folder),
                                  s.integer("detect_every", 5, min=1))  # fmt: skip
        s.done()
        return config


def _size(s: Section) -> tuple[int, int] | None:
    if "input_size" not in s:
        return None
    w, h = s.numbers("input_size", 2, min=1)
    return int(w), int(h)


def _pose(s: Section, folder: Path) -> BlazePoseConfig | OnnxPoseConfig:
    pose: BlazePoseConfig | OnnxPoseConfig
    if s.text("estimator", "blazepose", choices=("blazepose", "onnx")) == "blazepose":
        pose = BlazePoseConfig(
            s.integer("threads", 2, min=1), s.number("min_detection", 0.5, min=0, max=1),
            s.number("min_presence", 0.5, min=0, max=1), s.integer("max_people", 3, min=1, max=10),
            s.integer("redetect_every", 10, min=1),
        )  # fmt: skip
    else:
        pose = OnnxPoseConfig(
            folder / s.text("model"), s.text("head", choices=HEADS), _size(s),
            simcc_split=s.number("simcc_split", 2.0, min=0, exclusive_min=True),
            score_threshold=s.number("score_threshold", 0.5, min=0, max=1), threads=s.integer("threads", 2, min=1),
        )  # fmt: skip
    s.done()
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
    kind = s.text("detector", "none", choices=("none", "aruco", "yolo"))
    objects: ArucoObjectsConfig | YoloConfig | None = None
    if kind == "aruco":
        markers = {int(k): v for k, v in _classes(s, "markers", classes, keys_are_ids=True).items()}
        dictionary, count = read_aruco_dictionary(s, "dictionary", "DICT_4X4_50")
        if markers and max(markers) >= count:
            raise s.error(f"markers.{max(markers)}", f"a marker id of {dictionary} (0 to {count - 1})", max(markers))
        objects = ArucoObjectsConfig(markers, dictionary)
    elif kind == "yolo":
        objects = YoloConfig(
            folder / s.text("model"), s.text("layout", choices=LAYOUTS), _classes(s, "classes", classes, False),
            tuple(s.texts("names", [])), _size(s), s.number("score_threshold", 0.5, min=0, max=1),
            s.number("iou_threshold", 0.45, min=0, max=1),
        )  # fmt: skip
    s.done()
    return objects


def build_pose(config: BlazePoseConfig | OnnxPoseConfig, models: Path | None = None) -> PoseEstimator:
    """The configured pose estimator (model files are checked now)."""
    if isinstance(config, BlazePoseConfig):
        from modalities.pose.blazepose import BlazePose

        return BlazePose(models, config.threads, config.min_detection, config.min_presence, config.max_people,
                         config.redetect_every)  # fmt: skip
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
