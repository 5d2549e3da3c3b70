"""Image detections -> objects in the workplane frame: robust depth in the middle of the box,
deprojection through the camera intrinsics, the camera's pose on the calibrated workplane, and
identities kept from frame to frame."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from modalities.detection import Detection, Vec3
from modalities.detectors import ImageDetection
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.geometry.transform import RigidTransform


@dataclass
class _Track:
    class_id: str
    instance_id: str
    p_workplane: tuple[float, float, float]
    stamp: float


class ObjectLocaliser:
    """Places image detections in the workplane frame.

    Args:
        intrinsics: the colour camera's (the depth image is aligned to it).
        workplane_from_camera: the camera's pose in the workplane frame (the calibrated
            workplane's ``camera_from_workplane.inverse()``).
        inner: the central fraction of the box (each side) whose valid depths are medianed.
        track_radius_m: a detection this close to one seen before keeps its instance id (the
            same class's first, then another's); detections with a key (a marker id) are named
            by it.
        forget_after_s: tracks not seen for this long are dropped.
        min_depth_m, max_depth_m: valid depth range.

    ``dropped`` counts the detections left out (``no_depth``).
    """

    def __init__(self, intrinsics: CameraIntrinsics, workplane_from_camera: RigidTransform, inner: float = 0.5,
                 track_radius_m: float = 0.04, forget_after_s: float = 2.0, min_depth_m: float = 0.1,
                 max_depth_m: float = 10.0) -> None:  # fmt: skip
        if not 0.0 < inner <= 1.0:
            raise ValueError(f"inner must be in (0, 1], got {inner}")
        self.intrinsics, self.workplane_from_camera = intrinsics, workplane_from_camera
        self.inner, self.track_radius_m, self.forget_after_s = inner, track_radius_m, forget_after_s
        self.depth_range = (min_depth_m, max_depth_m)
        self.dropped: Counter[str] = Counter()
        self._tracks: list[_Track] = []
        self._next: Counter[str] = Counter()

    def depth_in_box(self, depth: DepthImage, box_px: tuple[float, float, float, float]) -> float:
        """Median valid depth (metres) of the box's middle, NaN when there is none."""
        x0, y0, x1, y1 = box_px
        cx, cy, hw, hh = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) * self.inner / 2, (y1 - y0) * self.inner / 2
        h, w = depth.shape
        u0, u1 = max(math.floor(cx - hw), 0), min(math.ceil(cx + hw) + 1, w)
        v0, v1 = max(math.floor(cy - hh), 0), min(math.ceil(cy + hh) + 1, h)
        if u0 >= u1 or v0 >= v1:
            return math.nan
        m = depth.data[v0:v1, u0:u1].astype(np.float64) * depth.scale_m
        valid = m[(m >= self.depth_range[0]) & (m <= self.depth_range[1])]
        return float(np.median(valid)) if valid.size else math.nan

    def locate(self, found: list[ImageDetection], depth: DepthImage, stamp: float) -> list[Detection]:
        """The detections with depth, in the workplane frame, with instance ids."""
        self._tracks = [t for t in self._tracks if stamp - t.stamp <= self.forget_after_s]
        located: list[tuple[ImageDetection, Vec3]] = []
        for d in sorted(found, key=lambda d: -d.score):
            z = self.depth_in_box(depth, d.box_px)
            if not math.isfinite(z):
                self.dropped["no_depth"] += 1
                continue
            p_camera = self.intrinsics.deproject(np.array([d.center_px]), np.array([z]))[0]
            x, y, z_workplane = (float(v) for v in self.workplane_from_camera.apply(p_camera))
            located.append((d, (x, y, z_workplane)))
        ids = self._identify(located)
        out = []
        for (d, p_workplane), instance in zip(located, ids, strict=True):
            self._remember(d.class_id, instance, p_workplane, stamp)
            out.append(Detection(d.class_id, instance, p_workplane, d.score, stamp))
        return out

    def _identify(self, located: list[tuple[ImageDetection, Vec3]]) -> list[str]:
        """Instance ids: a marker's key names its detection; the others take the nearest free
        track within the radius, those of their own class first (every detection), then of
        another class: an object the detector calls something else in one frame keeps its id,
        so the detection filter's class votes see the flicker, and a bolt lying in a bolt hole
        keeps two."""
        ids: list[str | None] = [f"{d.class_id}_{d.key}" if d.key is not None else None for d, _ in located]
        taken = {i for i in ids if i is not None}
        for same_class in (True, False):
            for k, (d, p_workplane) in enumerate(located):
                if ids[k] is not None:
                    continue
                near = [(math.dist(t.p_workplane, p_workplane), t.instance_id) for t in self._tracks
                        if t.instance_id not in taken and (t.class_id == d.class_id) == same_class
                        and math.dist(t.p_workplane, p_workplane) <= self.track_radius_m]  # fmt: skip
                if near:
                    ids[k] = min(near)[1]
                    taken.add(min(near)[1])
        for k, (d, _) in enumerate(located):
            if ids[k] is None:
                self._next[d.class_id] += 1
                ids[k] = f"{d.class_id}_{self._next[d.class_id]}"
        return [i for i in ids if i is not None]

    def _remember(self, class_id: str, instance: str, p_workplane: tuple[float, float, float], stamp: float) -> None:
        """A track keeps the class it was first seen with (one frame's other class does not
        take it over)."""
        before = next((t for t in self._tracks if t.instance_id == instance), None)
        self._tracks = [t for t in self._tracks if t.instance_id != instance]
        self._tracks.append(_Track(before.class_id if before else class_id, instance, p_workplane, stamp))
