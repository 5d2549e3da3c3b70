"""Letterboxing: an image scaled to fit a model's square input with its aspect ratio kept,
padded evenly, and the map from the model's pixels back to the image's."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Letterbox:
    """``input = image * scale + (pad_x, pad_y)``, in pixels."""

    scale: float
    pad_x: float
    pad_y: float

    def to_image(self, points: FloatArray) -> FloatArray:
        """(..., 2) model-input pixels -> image pixels."""
        out: FloatArray = (np.asarray(points, dtype=np.float64) - [self.pad_x, self.pad_y]) / self.scale
        return out


def letterbox(image: NDArray[np.uint8], size: tuple[int, int], fill: int = 114) -> tuple[NDArray[np.uint8], Letterbox]:
    """``image`` (H, W, C) scaled into a (size[1], size[0], C) canvas (size: width, height),
    centred, padded with ``fill`` (Ultralytics' grey)."""
    h, w = image.shape[:2]
    tw, th = size
    scale = min(tw / w, th / h)
    nw, nh = round(w * scale), round(h * scale)
    pad_x, pad_y = (tw - nw) / 2, (th - nh) / 2
    canvas = np.full((th, tw, image.shape[2]), fill, dtype=np.uint8)
    x0, y0 = round(pad_x - 0.1), round(pad_y - 0.1)
    interpolation = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    canvas[y0 : y0 + nh, x0 : x0 + nw] = cv2.resize(image, (nw, nh), interpolation=interpolation)
    return canvas, Letterbox(scale, float(x0), float(y0))
