"""Shared fixtures: the default cell, its simulated camera, the true workplane."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from app.cell import CellConfig
from app.sim.camera import SimulatedCamera
from modalities.workplane import Workplane

ROOT = Path(__file__).resolve().parent.parent
pytest_plugins = ("tests.ros_support",)  # the ROS tests' roscore fixture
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


def small_tree_ports(cell: CellConfig, *keys: str):
    """The cell's ports for a small tree tested tick by tick (a manual clock, a simulated
    robot, a console voice, no snap servers; the blackboard cleared) and a blackboard client
    that writes ``keys``, each set to None."""
    import py_trees

    from app.runtime.assembly import assemble_front
    from app.sim.robot import SimulatedRobot
    from app.sim.world import World
    from skills.clock import ManualClock
    from skills.events import EventLog
    from skills.speaker import ConsoleVoice, Speaker
    from trees.ports import CellPorts

    py_trees.blackboard.Blackboard.clear()
    clock = ManualClock()
    events = EventLog(clock)
    front = assemble_front(cell, clock, events)
    robot = SimulatedRobot(World(cell.objects, cell.areas), clock, cell)
    ports = CellPorts(cell, clock, events, front.inputs, {}, robot, Speaker(ConsoleVoice(clock), events))
    writer = py_trees.blackboard.Client(name="test")
    for key in keys:
        writer.register_key(key=key, access=py_trees.common.Access.WRITE)
        writer.set(key, None)
    return ports, writer
