"""Reading the images the command line is given, with errors that name the file."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from app.errors import InputError
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics


def read_color(path: str | Path, intrinsics: CameraIntrinsics | None = None) -> NDArray[np.uint8]:
    """A colour image (BGR, uint8); its size must match ``intrinsics`` when given."""
    if not Path(path).is_file():
        raise InputError(f"{path}: no such image file")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise InputError(f"{path}: not an image OpenCV can read (expected PNG, JPEG...)")
    _check_size(path, image.shape[1], image.shape[0], intrinsics)
    return np.asarray(image, dtype=np.uint8)


def read_depth(path: str | Path, scale_m: float = 0.001, intrinsics: CameraIntrinsics | None = None) -> DepthImage:
    """A 16-bit single-channel depth PNG (units of ``scale_m``; 0 = no depth)."""
    if not Path(path).is_file():
        raise InputError(f"{path}: no such depth image file")
    data = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if data is None:
        raise InputError(f"{path}: not an image OpenCV can read (expected a 16-bit PNG)")
    if data.ndim != 2 or data.dtype != np.uint16:
        raise InputError(
            f"{path}: expected a 16-bit single-channel depth PNG, got {data.dtype} with shape {data.shape}"
        )
    if not (np.isfinite(scale_m) and scale_m > 0):
        raise InputError(f"depth scale must be a positive number of metres per unit, got {scale_m}")
    _check_size(path, data.shape[1], data.shape[0], intrinsics)
    return DepthImage(data, scale_m)


def write_depth(path: str | Path, depth: DepthImage) -> None:
    if not cv2.imwrite(str(path), np.asarray(depth.data, dtype=np.uint16)):
        raise InputError(f"{path}: could not write the depth image")


def write_image(path: str | Path, image: NDArray[np.uint8]) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), image):
        raise InputError(f"{path}: could not write the image (unknown extension?)")


def _check_size(path: str | Path, width: int, height: int, intrinsics: CameraIntrinsics | None) -> None:
    if intrinsics is not None and (width, height) != (intrinsics.width, intrinsics.height):
        raise InputError(
            f"{path}: image is {width}x{height}, the intrinsics are {intrinsics.width}x{intrinsics.height}"
        )
