"""Rotated square regions of interest in an image: built from two alignment points (the
BlazePose way: a body centre and a point giving size and rotation), cropped to a model's
input, and the crop's coordinates mapped back to the image."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Roi:
    """A square region of an image, rotated.

    Attributes:
        center: (x, y) pixels.
        size: side, pixels.
        rotation: radians; 0 when the person is upright, positive when the crop's up
            direction leans to the image's right (clockwise on screen, y down).
    """

    center: tuple[float, float]
    size: float
    rotation: float

    @staticmethod
    def from_alignment(start: FloatArray, end: FloatArray, scale: float = 1.25,
                       target_angle: float = math.pi / 2) -> Roi:  # fmt: skip
        """MediaPipe's ``AlignmentPointsRectsCalculator`` then ``RectTransformationCalculator``
        (square, scaled): centred on ``start`` (pixels), side twice ``|end - start|`` times
        ``scale``, turned so that ``start -> end`` points up in the crop."""
        dx, dy = float(end[0] - start[0]), float(end[1] - start[1])
        side = 2.0 * math.hypot(dx, dy) * scale
        rotation = target_angle - math.atan2(-dy, dx)
        rotation = rotation - 2 * math.pi * math.floor((rotation + math.pi) / (2 * math.pi))
        return Roi((float(start[0]), float(start[1])), side, rotation)

    def crop_from_image(self, crop_size: int) -> FloatArray:
        """The (2, 3) affine map from crop pixels to image pixels."""
        c, s = math.cos(self.rotation), math.sin(self.rotation)
        k = self.size / crop_size
        half = crop_size / 2
        linear = k * np.array([[c, -s], [s, c]])
        offset = np.asarray(self.center) - linear @ np.array([half, half])
        return np.hstack([linear, offset[:, None]])

    def crop(self, image: NDArray[np.uint8], crop_size: int) -> NDArray[np.uint8]:
        """The region resampled to (crop_size, crop_size, C); outside the image is black."""
        m = self.crop_from_image(crop_size)
        out = cv2.warpAffine(
            image, m, (crop_size, crop_size), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0),
        )  # fmt: skip
        return np.asarray(out, dtype=np.uint8)

    def to_image(self, points_crop: FloatArray, crop_size: int) -> FloatArray:
        """(N, 2) crop pixels -> (N, 2) image pixels."""
        m = self.crop_from_image(crop_size)
        p = np.asarray(points_crop, dtype=np.float64)
        out: FloatArray = p @ m[:, :2].T + m[:, 2]
        return out
