"""``python -m app bench render``: the rendered camera's figures. Frames per second of
pybullet's CPU renderer at 640x480 and at the cell's own size (1280x720 on the default cell),
CPU time per frame; then the workplane calibrated from rendered frames (the markers' centres
at the rendered depth, as ``calibrate aruco`` does) against the true board, and how many of
the cell's objects the cell's detector finds in the pixels with the Panda at rest (READY) and
parked out of the camera's way (PARKED)."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.sim import panda
from app.sim.physics import PhysicsCell
from app.sim.rendering import CellRenderer, object_tags
from modalities.calibration import corners_from_aruco
from modalities.perception import build_detector
from modalities.workplane import CORNER_NAMES

SIZES = ((640, 480), None)  # None: the cell's camera's own size


def measure(cell: CellConfig, frames: int = 10, seed: int = 0,
            progress: Callable[[str], None] = lambda _: None) -> dict[str, Any]:  # fmt: skip
    rates = []
    for size in SIZES:
        k = cell.camera.intrinsics
        if size is not None:  # the same field of view at another size
            s = size[0] / k.width
            k = dataclasses.replace(k, width=size[0], height=size[1], fx=k.fx * s, fy=k.fy * s,
                                    ppx=(size[0] - 1) / 2, ppy=(size[1] - 1) / 2)  # fmt: skip
        physics = PhysicsCell(cell, cell.objects, visuals=True)  # a world of its own: each renderer adds its pictures
        renderer = CellRenderer(physics, cell, np.random.default_rng(seed), intrinsics=k)
        renderer.render()  # the textures loaded
        wall, cpu = time.perf_counter(), time.process_time()
        for _ in range(frames):
            renderer.render()
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        rates.append({"size": [k.width, k.height], "fps": frames / wall, "cpu_ms_per_frame": cpu / frames * 1000})
        progress(f"{k.width}x{k.height}: {frames / wall:.1f} frames/s")
        renderer.close()
        physics.close()
    physics = PhysicsCell(cell, cell.objects, visuals=True)
    renderer = CellRenderer(physics, cell, np.random.default_rng(seed))
    seen = {}
    detector = build_detector(cell.perception.objects)
    for name, q in (("ready", panda.READY), ("parked", panda.PARKED)):
        physics.place_arm(q)
        colour, _ = renderer.render()
        seen[name] = len(detector.detect(colour)) if detector is not None else None
    images, depths = zip(*(renderer.render() for _ in range(3)), strict=True)
    b = cell.board
    bgr = [c[..., ::-1].copy() for c in images]
    found = corners_from_aruco(bgr, renderer.intrinsics, depths=list(depths), dictionary=b.marker_dictionary,
                               ids=list(b.marker_ids), marker_size_m=b.marker_size_m)  # fmt: skip
    truth = cell.camera.camera_from_workplane.apply(b.corners_workplane)
    errors_mm = np.linalg.norm(found.corners_camera - truth, axis=1) * 1000
    renderer.close()
    physics.close()
    return {
        "rates": rates,
        "calibration_error_mm": {name: round(float(e), 2) for name, e in zip(CORNER_NAMES, errors_mm, strict=True)},
        "calibration_method": found.method,
        "objects": len(cell.objects),
        "tagged": len(object_tags(cell)),
        "objects_found": seen,
    }
