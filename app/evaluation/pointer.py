"""A simulated operator pointing through the whole perception pipeline: joints with the
pointing error -> keypoints and depth from the simulated camera -> the real refinery, the
operator policy and the snap inputs (:attr:`Pointer.inputs`, which the protocols' strategies
read)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from app.cell import CellConfig
from app.runtime.assembly import assemble_front
from app.sim.camera import SimulatedCamera
from app.sim.operator import PointingError, skeleton
from modalities.keypoints import layout
from modalities.refinery import GesturePoint
from modalities.workplane import Workplane
from skills.events import EventLog
from skills.perception import PerceptionPipeline

FPS = 30.0
KEYPOINT_NOISE_PX = 1.0
DEPTH_NOISE_M = 0.002


class Pointer:
    def __init__(self, cell: CellConfig, workplane: Workplane, rng: np.random.Generator) -> None:
        m = cell.camera
        self.cell = cell
        self.camera = SimulatedCamera(m.intrinsics, m.camera_from_workplane, m.depth_scale_m)
        self.depth = self.camera.table_image()
        self.t = 0.0
        self.front = assemble_front(cell, lambda: self.t, EventLog(lambda: self.t), workplane=workplane)
        self.inputs = self.front.inputs
        self.rng = rng
        self.layout = layout("openpose18")
        self._joints = {f"{arm}_{j}" for arm in ("right", "left") for j in ("shoulder", "elbow", "wrist")}

    @property
    def perception(self) -> PerceptionPipeline:
        assert self.front.perception is not None
        return self.front.perception

    def gesture(
        self,
        hand: str,
        target: tuple[float, float],
        error: PointingError,
        points: int,
        until: Callable[[GesturePoint], bool] | None = None,
    ) -> list[GesturePoint]:
        """One gesture at ``target`` until the refinery has given ``points`` gesture points, or
        until ``until`` says a point was enough (a selection was made)."""
        self.t += 1.0  # the arm rests between gestures: the buffer goes stale
        offset = error.gesture_offset(self.rng)
        out: list[GesturePoint] = []
        for _ in range(points + 10 * self.cell.gesture.buffer_size):
            self.t += 1 / FPS
            aim = error.aim(self.cell.operator, hand, target, self.rng, offset)
            joints = skeleton(self.cell.operator, {hand: aim})
            used = {k: v for k, v in joints.items() if k in self._joints}
            pose, saved, _ = self.camera.observe(
                self.depth, used, self.layout, noise_px=KEYPOINT_NOISE_PX, noise_m=DEPTH_NOISE_M, rng=self.rng
            )
            try:
                frame = self.perception.poses(self.t, [pose], self.depth)
            finally:
                self.camera.restore(self.depth, saved)
            for f in frame.people:
                if hand in f.points:
                    out.append(f.points[hand])
                    if until is not None and until(f.points[hand]):
                        return out
            if len(out) >= points:
                break
        return out
