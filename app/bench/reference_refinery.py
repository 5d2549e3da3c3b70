"""The refinery written the straightforward way, in the reference's style, as the benchmark's
baseline: one joint at a time with small NumPy arrays, a per-pixel deprojection function like
``rs2_deproject_pixel_to_point``, Python list buffers.

It keeps our fixes (window median depth, polygon test, per-person buffers) so that it
computes the same hits as :class:`~modalities.refinery.GesturingRefinery` and the timing
compares like with like; the bench checks that the two agree.
"""

from __future__ import annotations

import numpy as np

from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.geometry.polygon import points_in_polygon
from modalities.keypoints import Pose2D
from modalities.refinery import ARMS, RefineryParams
from modalities.workplane import Workplane


def deproject_pixel_to_point(intrinsics: CameraIntrinsics, pixel: list[float], depth: float) -> list[float]:
    """librealsense's ``rs2_deproject_pixel_to_point`` for an undistorted stream."""
    x = (pixel[0] - intrinsics.ppx) / intrinsics.fx
    y = (pixel[1] - intrinsics.ppy) / intrinsics.fy
    return [depth * x, depth * y, depth]


class ReferenceStyleRefinery:
    def __init__(self, workplane: Workplane, intrinsics: CameraIntrinsics, params: RefineryParams) -> None:
        self.workplane = workplane
        self.intrinsics = intrinsics
        self.params = params
        self.normal = workplane.plane_camera.normal
        self.d = workplane.plane_camera.offset
        self.buffers: dict[tuple[int, str], list[np.ndarray]] = {}

    def process(self, stamp: float, poses: list[Pose2D], depth: DepthImage) -> list[dict[str, object]]:
        out = []
        for person, pose in enumerate(poses):
            result: dict[str, object] = {}
            for arm in ARMS:
                joints = []
                for name in self.params.ray.joints(arm):
                    index = pose.layout.index(name)
                    if index is None:
                        break
                    u, v, conf = pose.keypoints[index]
                    if conf < self.params.min_confidence or u < 0 or v < 0:
                        break
                    if u > self.intrinsics.width - 0.5 or v > self.intrinsics.height - 0.5:
                        break
                    z = self.depth_at(depth, u, v)
                    if np.isnan(z):
                        break
                    joints.append(np.array(deproject_pixel_to_point(self.intrinsics, [u, v], z)))
                if len(joints) < 2:
                    result[arm] = None
                    continue
                shoulder, wrist = joints
                direction = wrist - shoulder
                denom = np.dot(self.normal, direction)
                if abs(denom) <= 1e-6 * np.linalg.norm(direction):
                    result[arm] = None
                    continue
                t = -(np.dot(self.normal, shoulder) + self.d) / denom
                if t <= 0 or np.linalg.norm(direction) < self.params.min_ray_length_m:
                    result[arm] = None
                    continue
                hit = shoulder + t * direction
                hit_workplane = self.workplane.workplane_from_camera(hit)
                if not points_in_polygon(hit_workplane[:2], self.workplane.outline_workplane)[0]:
                    result[arm] = None
                    continue
                buffer = self.buffers.setdefault((person, arm), [])
                buffer.append(hit_workplane)
                if len(buffer) > self.params.buffer_size:
                    buffer.pop(0)
                result[arm] = np.mean(buffer, axis=0) if len(buffer) >= self.params.min_samples else None
            out.append(result)
        return out

    def depth_at(self, depth: DepthImage, u: float, v: float) -> float:
        r = self.params.depth_window_px // 2
        ui, vi = round(u), round(v)
        window = depth.data[max(vi - r, 0) : vi + r + 1, max(ui - r, 0) : ui + r + 1].astype(np.float64)
        window = window * depth.scale_m
        valid = window[(window >= self.params.depth_min_m) & (window <= self.params.depth_max_m)]
        return float(np.median(valid)) if valid.size else float("nan")
