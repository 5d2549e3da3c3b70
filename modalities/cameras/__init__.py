"""RGB-D camera sources: the port (:class:`Camera`) and the frame it gives.

Implementations: :mod:`modalities.cameras.realsense` (a RealSense device, depth aligned to
colour), :mod:`modalities.cameras.folder` (a recorded folder, and its recorder); the
simulated camera lives with the simulated cell (``app/sim``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from modalities.errors import CameraError as CameraError
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics


@dataclass(frozen=True)
class RgbdFrame:
    """One colour frame and the depth aligned to it.

    Attributes:
        stamp: seconds (the device's clock, or the recording's).
        color_rgb: (H, W, 3) uint8, RGB.
        depth: aligned to ``color_rgb`` (same size).
    """

    stamp: float
    color_rgb: NDArray[np.uint8]
    depth: DepthImage


class Camera(Protocol):
    """An RGB-D source. ``read`` blocks for at most one frame period."""

    intrinsics: CameraIntrinsics
    frame_id: str

    def read(self) -> RgbdFrame | None:
        """The next frame, or None when the source has ended (a recording's last frame)."""
        ...

    def close(self) -> None: ...
