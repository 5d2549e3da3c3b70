"""The reference's per-frame path (``gesture_pointer``), rebuilt faithfully for the benchmark,
faults included, from what its public code does ("The gesturing refinery" in modalities/README.md
lists them):

- the missing-keypoint check compares a message to -1 and is always true: (-1, -1)
  keypoints are used (a negative pixel index reads the image from its far end);
- depth is read at one pixel, no filtering (holes give zero-depth joints);
- the plane's normal is the cross product of two corner edges (three corners), ``d = -n.P``,
  ``t = -(n.p0 + d) / (n.u)`` when ``|n.u| > 1e-8`` (no test that the ray points at it);
- "inside the workspace" is the axis-aligned box of the 3-D corners in the camera frame;
- one buffer of 5 per arm, shared by everyone in view, never cleared; its ``np.nanmean`` is
  published while it is full and there were at most 10 misses in a row.

Points are in the camera frame, as the reference publishes them.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.keypoints import Pose2D
from modalities.workplane import Workplane

FloatArray = NDArray[np.float64]
_JOINTS = {"right": ("right_shoulder", "right_wrist"), "left": ("left_shoulder", "left_wrist")}


def deproject_pixel_to_point(intrinsics: CameraIntrinsics, pixel: list[float], depth: float) -> list[float]:
    """librealsense's ``rs2_deproject_pixel_to_point`` for an undistorted stream."""
    x = (pixel[0] - intrinsics.ppx) / intrinsics.fx
    y = (pixel[1] - intrinsics.ppy) / intrinsics.fy
    return [depth * x, depth * y, depth]


class ReferenceRefinery:
    """The reference's gesturing tool, one frame at a time: :meth:`process` returns each arm's
    published point (camera frame) or None."""

    def __init__(self, workplane: Workplane, intrinsics: CameraIntrinsics, buffer_size: int = 5,
                 max_misses: int = 10) -> None:  # fmt: skip
        self.intrinsics = intrinsics
        corners = np.asarray(workplane.corners_camera, dtype=np.float64)  # lower-left, upper-left, upper-right, ...
        self.normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])  # three corners only
        self.normal = self.normal / np.linalg.norm(self.normal)
        self.d = -float(np.dot(self.normal, corners[0]))
        self.box_min, self.box_max = corners.min(axis=0), corners.max(axis=0)
        self.buffer_size, self.max_misses = buffer_size, max_misses
        self.buffers: dict[str, deque[FloatArray]] = {arm: deque(maxlen=buffer_size) for arm in _JOINTS}
        self.misses = dict.fromkeys(_JOINTS, 0)

    def process(self, stamp: float, poses: list[Pose2D], depth: DepthImage) -> dict[str, FloatArray | None]:
        published: dict[str, FloatArray | None] = dict.fromkeys(_JOINTS)
        for pose in poses:  # everyone feeds the same buffers
            for arm, (shoulder, wrist) in _JOINTS.items():
                hit = self._hit(pose, shoulder, wrist, depth)
                buffer = self.buffers[arm]
                if hit is not None:
                    buffer.append(hit)
                    self.misses[arm] = 0
                else:
                    self.misses[arm] += 1
                if len(buffer) == self.buffer_size and self.misses[arm] <= self.max_misses:
                    published[arm] = np.nanmean(buffer, axis=0)
        return published

    def _hit(self, pose: Pose2D, shoulder: str, wrist: str, depth: DepthImage) -> FloatArray | None:
        points = []
        for name in (shoulder, wrist):
            index = pose.layout.index(name)
            if index is None:
                return None
            u, v, _ = pose.keypoints[index]  # (-1, -1) passes: the check is always true
            z = float(depth.data[int(v), int(u)]) * depth.scale_m  # one pixel, no filtering
            points.append(np.array(deproject_pixel_to_point(self.intrinsics, [u, v], z)))
        p0, p1 = points
        direction = p1 - p0
        denom = float(np.dot(self.normal, direction))
        if abs(denom) <= 1e-8:
            return None
        t = -(float(np.dot(self.normal, p0)) + self.d) / denom
        hit = p0 + t * direction
        if np.all(hit >= self.box_min) and np.all(hit <= self.box_max):
            return hit
        return None
