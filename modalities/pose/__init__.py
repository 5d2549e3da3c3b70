"""Pose estimation: the port (:class:`PoseEstimator`) and its implementations.

- :mod:`modalities.pose.blazepose`: Google's BlazePose (detector + landmark model) on LiteRT,
  offline, the default;
- :mod:`modalities.pose.onnx_pose`: ONNX models the user brings, through onnxruntime;
- poses from outside (OpenPose JSON files): :func:`modalities.keypoints.read_openpose_json`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from modalities.keypoints import Pose2D


class PoseEstimator(Protocol):
    """Estimates people's 2-D keypoints in colour images of one camera, frame after frame."""

    def estimate(self, image_rgb: NDArray[np.uint8]) -> list[Pose2D]:
        """The people in ``image_rgb`` ((H, W, 3) uint8, RGB), keypoints in its pixels."""
        ...

    def reset(self) -> None:
        """Forget what was tracked between frames (a new camera, a jump in time)."""
        ...


@runtime_checkable
class FocusesOnOperator(Protocol):
    """A pose estimator that runs the operator's landmarks on every frame and other people's
    less often (:mod:`modalities.pose.schedule`): told the operator after each frame."""

    def focus(self, operator: int | None) -> None: ...
