"""Shared fixtures: the default cell, its simulated camera, the true workplane."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.cell import CellConfig
from app.sim.camera import SimulatedCamera
from modalities.workplane import Workplane

ROOT = Path(__file__).resolve().parent.parent
CELL_PATH = ROOT / "config" / "cell.yaml"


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
