"""YOLO object detectors exported to ONNX (Ultralytics YOLOv5 and YOLOv8 output layouts),
through onnxruntime.

- input: the RGB image letterboxed to the model's size, NCHW float in [0, 1];
- YOLOv5 output (1, N, 5 + C): box centre x, y, width, height (input pixels), objectness,
  C class probabilities; score = objectness x class probability;
- YOLOv8 output (1, 4 + C, N): box, then C class probabilities (no objectness);
- then a score threshold, class-wise NMS, boxes back to image pixels, and the model's labels
  mapped to the cell's classes (labels the cell does not map are dropped).
"""

from __future__ import annotations

import ast
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.detectors import ImageDetection
from modalities.detectors.letterbox import letterbox
from modalities.detectors.onnx_session import open_session, static_input_size
from modalities.geometry.boxes import nms
from modalities.models import ModelError

FloatArray = NDArray[np.float64]
LAYOUTS = ("yolov5", "yolov8")


@dataclass(frozen=True)
class YoloConfig:
    """``detector: {kind: yolo, ...}`` in the cell configuration.

    Attributes:
        model: the ONNX file.
        layout: ``yolov5`` or ``yolov8``.
        classes: the model's label -> the cell's class id.
        names: the model's labels by class index; empty: read from the model's metadata
            (Ultralytics exports store them as ``names``).
        input_size: (width, height); None: the model's own (fixed) input size.
        score_threshold, iou_threshold: detection and NMS thresholds.
    """

    model: Path
    layout: str
    classes: Mapping[str, str]
    names: Sequence[str] = field(default_factory=tuple)
    input_size: tuple[int, int] | None = None
    score_threshold: float = 0.5
    iou_threshold: float = 0.45
    threads: int = 2

    def __post_init__(self) -> None:
        if self.layout not in LAYOUTS:
            raise ValueError(f"YOLO layout must be one of {', '.join(LAYOUTS)}, got {self.layout!r}")
        for name, value in (("score_threshold", self.score_threshold), ("iou_threshold", self.iou_threshold)):
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {value}")


def decode(
    output: NDArray[np.floating], layout: str, num_classes: int
) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
    """Boxes (N, 4) as x_min, y_min, x_max, y_max (input pixels), best scores (N,) and classes
    (N,) from one image's raw output, in either layout."""
    out = np.asarray(output, dtype=np.float64)
    out = out[0] if out.ndim == 3 else out
    if layout == "yolov8":
        if out.shape[0] != 4 + num_classes:
            raise ValueError(f"YOLOv8 output must be (4 + {num_classes}, N), got {out.shape}")
        rows = out.T
        probabilities = rows[:, 4:]
    else:
        if out.shape[1] != 5 + num_classes:
            raise ValueError(f"YOLOv5 output must be (N, 5 + {num_classes}), got {out.shape}")
        rows = out
        probabilities = rows[:, 5:] * rows[:, 4:5]
    classes = np.argmax(probabilities, axis=1)
    scores = probabilities[np.arange(len(rows)), classes]
    cx, cy, w, h = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    boxes = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)
    return boxes, scores, classes.astype(np.intp)


def model_names(session: Any) -> list[str]:
    """The labels an Ultralytics export keeps in its metadata (``{0: 'person', ...}``)."""
    text = session.get_modelmeta().custom_metadata_map.get("names")
    if not text:
        return []
    try:
        names = ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return []
    if isinstance(names, dict):
        return [str(names[k]) for k in sorted(names)]
    return [str(n) for n in names] if isinstance(names, list) else []


class YoloDetector:
    """The :class:`~modalities.detectors.ObjectDetector` on a YOLO ONNX model.

    Raises:
        ModelError: the model is missing or unloadable, has no labels, or has no fixed input
            size and none is configured.
        ValueError: a label in ``classes`` that the model does not have.
    """

    def __init__(self, config: YoloConfig) -> None:
        self.config = config
        self.session = open_session(config.model, config.threads)
        self.input_name = self.session.get_inputs()[0].name
        self.names = list(config.names) or model_names(self.session)
        if not self.names:
            raise ModelError(f"{config.model}: no class labels in the model; give them as `names:`")
        unknown = sorted(set(config.classes) - set(self.names))
        if unknown:
            raise ValueError(f"{config.model}: labels {unknown} are not the model's ({', '.join(self.names)})")
        size = config.input_size or static_input_size(self.session)
        if size is None:
            raise ModelError(f"{config.model}: the input size is not fixed; give it as `input_size: [W, H]`")
        self.input_size = size

    def detect(self, image_rgb: NDArray[np.uint8]) -> list[ImageDetection]:
        canvas, box = letterbox(image_rgb, self.input_size)
        tensor = np.ascontiguousarray(canvas.transpose(2, 0, 1)[None], dtype=np.float32) / 255.0
        (output,) = self.session.run(None, {self.input_name: tensor})[:1]
        boxes, scores, classes = decode(output, self.config.layout, len(self.names))
        keep = scores >= self.config.score_threshold
        boxes, scores, classes = boxes[keep], scores[keep], classes[keep]
        found = []
        for i in nms(boxes, scores, self.config.iou_threshold, classes):
            label = self.names[classes[i]]
            if label not in self.config.classes:
                continue
            corners = box.to_image(boxes[i].reshape(2, 2))
            h, w = image_rgb.shape[:2]
            x0, y0 = np.clip(corners[0], 0, [w, h])
            x1, y1 = np.clip(corners[1], 0, [w, h])
            found.append(ImageDetection(self.config.classes[label], float(scores[i]),
                                        (float(x0), float(y0), float(x1), float(y1)),
                                        (float(x0 + x1) / 2, float(y0 + y1) / 2)))  # fmt: skip
        return found
