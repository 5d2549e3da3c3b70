"""Shared fixtures: the default cell, its simulated camera, the true workplane."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from app.cell import CellConfig
from app.sim.camera import SimulatedCamera
from modalities.workplane import Workplane

ROOT = Path(__file__).resolve().parent.parent
CELL_PATH = ROOT / "config" / "cell.yaml"

# Property tests judge behaviour, not the machine's speed: on a loaded 2-core CI machine one
# draw can take seconds (seen: 2.5 s), which hypothesis would report as a failure.
settings.register_profile("project", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("project")


@pytest.fixture(scope="session")
def cell() -> CellConfig:
    return CellConfig.load(CELL_PATH)


@pytest.fixture(scope="session")
def camera(cell: CellConfig) -> SimulatedCamera:
    m = cell.camera
    return SimulatedCamera(m.intrinsics, m.camera_from_workplane, m.depth_scale_m)


@pytest.fixture(scope="session")
def true_workplane(cell: CellConfig) -> Workplane:
    """The workplane built from the exact board corners."""
    return Workplane.from_corners(cell.camera.camera_from_workplane.apply(cell.board.corners_workplane))
