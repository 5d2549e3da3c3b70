"""`python -m app bench refinery`: cost per frame of the gesturing refinery.

One person pointing with both arms, 1280 x 720 aligned depth, the default cell. Measured in
the same run: the refinery, and the reference-style baseline computing the same hits.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from app.bench.reference_refinery import ReferenceStyleRefinery
from app.sim.camera import SimulatedCamera
from app.sim.operator import skeleton
from modalities.cell import CellConfig
from modalities.keypoints import layout
from modalities.refinery import GesturingRefinery
from modalities.workplane import Workplane


def run(cell: CellConfig, frames: int = 3000, repeats: int = 5) -> dict[str, Any]:
    """Time both implementations (best of ``repeats`` runs of ``frames`` frames each)."""
    camera = SimulatedCamera(cell.camera.intrinsics, cell.camera.camera_from_workplane, cell.camera.depth_scale_m)
    joints = skeleton(cell.operator, {"right": (0.30, 0.30), "left": (0.50, 0.25)})
    depth = camera.render_depth(joints)
    poses = [camera.keypoints(joints, layout("openpose18"))]
    workplane = Workplane.from_corners(cell.camera.camera_from_workplane.apply(cell.board.corners_workplane))

    ours = GesturingRefinery(workplane, cell.camera.intrinsics, cell.gesture, cell.robot.base_from_workplane)
    base = ReferenceStyleRefinery(workplane, cell.camera.intrinsics, cell.gesture)

    def per_frame_us(process: Any) -> tuple[float, Any]:
        best, stamp, last = np.inf, 0.0, None
        for _ in range(repeats):
            start = time.perf_counter()
            for _ in range(frames):
                stamp += 1 / 30
                last = process(stamp, poses, depth)
            best = min(best, (time.perf_counter() - start) / frames * 1e6)
        return float(best), last

    ours_us, ours_last = per_frame_us(ours.process)
    base_us, base_last = per_frame_us(base.process)
    ours_xy = ours_last[0].points["right"].xy
    base_xy = base_last[0]["right"]
    agree_m = float(np.hypot(ours_xy[0] - base_xy[0], ours_xy[1] - base_xy[1]))
    return {
        "us_per_frame": round(ours_us, 2),
        "baseline_us_per_frame": round(base_us, 2),
        "speedup": round(base_us / ours_us, 2),
        "frames": frames,
        "repeats": repeats,
        "image": [cell.camera.intrinsics.width, cell.camera.intrinsics.height],
        "agreement_m": agree_m,
        "right_point_workplane": [round(v, 4) for v in ours_xy],
        "goal_us_per_frame": 50.0,
    }
