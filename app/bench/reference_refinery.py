"""The reference's per-frame path (``gesture_pointer``), rebuilt faithfully for the benchmark,
in cost as well as in faults, from what its public code does ("The gesturing refinery" in
modalities/README.md lists the faults):

- one pose message per person, each handled whole: both arms updated, then both published
  (so several people feed, and publish from, the same two buffers);
- keypoints are integer pixels (OpenDR's ``OpenDRPose2DKeypoint``); the missing-keypoint
  check compares a message to -1 and is always true: (-1, -1) keypoints are used (a
  negative index reads the image from its far end);
- depth is read at one pixel, no filtering (holes give zero-depth joints), and deprojected
  as ``rs2_deproject_pixel_to_point`` does, in the depth image's units (millimetres);
- the plane's normal is ``cross(upper_left - upper_right, lower_right - upper_right)`` over
  its norm plus 1e-6, ``d = -n . lower_right``; ``t = -(n.p0 + d) / (n.u)`` when
  ``|n.u| > 1e-8`` (no test that the ray points at it), in NumPy;
- "inside the workspace" is the open axis-aligned box of the four 3-D corners (camera frame);
- one buffer of 5 per arm as three deques (x, y, z), never cleared; while it has been full
  once and there were at most 10 misses in a row, the published point is three
  ``np.round(np.nanmean(deque), 5)``: six per frame and person for the two arms.

Points are returned in the camera frame, in metres, as the reference publishes them.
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
_JOINTS = {"left": ("left_shoulder", "left_wrist"), "right": ("right_shoulder", "right_wrist")}  # its order
LOWER_LEFT, UPPER_LEFT, UPPER_RIGHT, LOWER_RIGHT = range(4)  # the reference's corner order


def deproject_pixel_to_point(intrinsics: CameraIntrinsics, pixel: list[int], depth: float) -> list[float]:
    """librealsense's ``rs2_deproject_pixel_to_point`` for an undistorted stream."""
    x = (pixel[0] - intrinsics.ppx) / intrinsics.fx
    y = (pixel[1] - intrinsics.ppy) / intrinsics.fy
    return [depth * x, depth * y, depth]


class PointerBuffer:
    """The reference's ``PointerBuffer``: three deques, a full flag, a count of misses."""

    def __init__(self, buffer_size: int = 5, none_count_limit: int = 10) -> None:
        self.x: deque[float] = deque(maxlen=buffer_size)
        self.y: deque[float] = deque(maxlen=buffer_size)
        self.z: deque[float] = deque(maxlen=buffer_size)
        self.full = False
        self.none_count = 0
        self.none_count_limit = none_count_limit

    def add(self, coordinate: FloatArray | None) -> None:
        if coordinate is not None:
            self.x.append(coordinate[0])
            self.y.append(coordinate[1])
            self.z.append(coordinate[2])
            self.none_count = 0
        else:
            self.none_count += 1
        if len(self.x) == self.x.maxlen:
            self.full = True

    def average(self) -> tuple[float, float, float] | None:
        if self.full and self.none_count <= self.none_count_limit:
            return (np.round(np.nanmean(self.x), 5), np.round(np.nanmean(self.y), 5), np.round(np.nanmean(self.z), 5))
        return None


class ReferenceRefinery:
    """The reference's gesturing tool, one frame at a time: :meth:`process` returns each arm's
    published point (camera frame, m) or None."""

    def __init__(self, workplane: Workplane, intrinsics: CameraIntrinsics, buffer_size: int = 5,
                 max_misses: int = 10, depth_scale_m: float = 0.001) -> None:  # fmt: skip
        """``depth_scale_m``: metres per depth unit; the reference computes in depth units."""
        self.intrinsics = intrinsics
        self.scale_m = depth_scale_m
        corners = np.asarray(workplane.corners_camera, dtype=np.float64) / depth_scale_m  # as deprojected
        p1, p2, p3 = corners[UPPER_LEFT], corners[UPPER_RIGHT], corners[LOWER_RIGHT]
        normal_v = np.cross(p1 - p2, p3 - p2)
        normal = normal_v / (np.linalg.norm(normal_v) + 1e-6)
        self.normal = np.append(normal, -np.dot(normal, p3))
        low, high = corners.min(axis=0), corners.max(axis=0)
        self.limits = [[low[i], high[i]] for i in range(3)]
        self.buffers = {arm: PointerBuffer(buffer_size, max_misses) for arm in _JOINTS}

    def process(self, stamp: float, poses: list[Pose2D], depth: DepthImage) -> dict[str, FloatArray | None]:
        published: dict[str, FloatArray | None] = dict.fromkeys(_JOINTS)
        for pose in poses:  # one message per person: everyone feeds, and publishes from, the same buffers
            for arm, (shoulder, wrist) in _JOINTS.items():
                self._update(pose, shoulder, wrist, depth, self.buffers[arm])
            for arm in _JOINTS:
                mean = self.buffers[arm].average()
                if mean is not None:
                    published[arm] = np.array(mean) * self.scale_m  # the reference divides by 1000
        return published

    def _update(self, pose: Pose2D, shoulder: str, wrist: str, depth: DepthImage, buffer: PointerBuffer) -> None:
        points = []
        for name in (shoulder, wrist):
            index = pose.layout.index(name)
            if index is None:
                buffer.add(None)
                return
            kp = pose.keypoints[index]
            pixel = [int(kp[0]), int(kp[1])]  # (-1, -1) passes: the check is always true
            points.append(deproject_pixel_to_point(self.intrinsics, pixel, depth.data[pixel[1], pixel[0]]))
        p0, p1 = points
        u = np.array(p1) - np.array(p0)
        normal = self.normal
        intersection = None
        if np.abs(np.dot(normal[:3], u)) > 1e-8:
            t = -(np.dot(normal[:3], p0) + normal[3]) / np.dot(normal[:3], u)
            intersection = p0 + t * u
            limits = self.limits
            if not (limits[0][0] < intersection[0] < limits[0][1] and limits[1][0] < intersection[1] < limits[1][1]
                    and limits[2][0] < intersection[2] < limits[2][1]):  # fmt: skip
                intersection = None
        buffer.add(intersection)
