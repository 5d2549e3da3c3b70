"""Object detection in colour images: the port (:class:`ObjectDetector`) and what it returns.

Implementations: :mod:`modalities.detectors.yolo` (YOLOv5 / YOLOv8 ONNX models through
onnxruntime), :mod:`modalities.detectors.aruco_objects` (ArUco-tagged objects, no model). Their
image detections become robot-frame :class:`~modalities.detection.Detection` through
:mod:`modalities.detectors.localisation`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class ImageDetection:
    """One object found in one image.

    Attributes:
        class_id: the cell's class id the detector's label maps to.
        score: confidence in [0, 1].
        box_px: (x_min, y_min, x_max, y_max) pixels.
        center_px: (u, v) pixel of the object's centre (the box centre, or a marker's).
        key: a stable identity when the detector knows one (an ArUco marker id), else None.
    """

    class_id: str
    score: float
    box_px: tuple[float, float, float, float]
    center_px: tuple[float, float]
    key: int | None = None


class ObjectDetector(Protocol):
    def detect(self, image_rgb: NDArray[np.uint8]) -> list[ImageDetection]:
        """The cell's objects in ``image_rgb`` ((H, W, 3) uint8, RGB)."""
        ...
