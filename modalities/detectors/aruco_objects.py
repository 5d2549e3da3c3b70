"""ArUco-tagged objects: each marker id stands for one object of a class (the paper's own
ground truth), found with OpenCV's ArUco detector; no model needed."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from modalities.calibration import detect_markers, marker_centre
from modalities.detectors import ImageDetection


class ArucoObjectDetector:
    """The :class:`~modalities.detectors.ObjectDetector` on ArUco markers.

    Args:
        markers: marker id -> the cell's class id.
        dictionary: an OpenCV ArUco dictionary name.
    """

    def __init__(self, markers: Mapping[int, str], dictionary: str = "DICT_4X4_50") -> None:
        self.markers = dict(markers)
        self.dictionary = dictionary

    def detect(self, image_rgb: NDArray[np.uint8]) -> list[ImageDetection]:
        found = []
        for marker_id, corners in sorted(detect_markers(np.ascontiguousarray(image_rgb[:, :, ::-1]),
                                                        self.dictionary).items()):  # fmt: skip
            if marker_id not in self.markers:
                continue
            (x0, y0), (x1, y1) = corners.min(axis=0), corners.max(axis=0)
            u, v = marker_centre(corners)
            found.append(ImageDetection(self.markers[marker_id], 1.0, (float(x0), float(y0), float(x1), float(y1)),
                                        (float(u), float(v)), key=marker_id))  # fmt: skip
        return found
