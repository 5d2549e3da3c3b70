"""``python -m app bench robot``: the simulated Panda's figures. Picks of every object of the
cell's world (each one placed back where it lay), a stop at a random moment of a pick,
timed and measured: how long each skill took (from its trajectories), how far the hand
travelled after each stop, the physics' step rate and its cost per simulated second."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.sim.physics import STEP_HZ
from app.sim.robot import SimulatedRobot
from app.sim.world import World
from skills.clock import ManualClock
from skills.robot import SkillStatus
from skills.snap.goal import SnapResult, TargetType

TICK_S = 0.1  # the decision layer's tick: the robot is polled at it


def measure(cell: CellConfig, stops: int = 20, seed: int = 0,
            progress: Callable[[str], None] = lambda _: None) -> dict[str, Any]:  # fmt: skip
    rng = np.random.default_rng(seed)
    clock = ManualClock()
    world = World(cell.objects, cell.areas)
    robot = SimulatedRobot(world, clock, cell)
    durations: dict[str, list[float]] = {"pick": [], "place": []}
    failures: list[str] = []
    cpu, simulated = 0.0, 0.0

    def until_done() -> SkillStatus:
        nonlocal cpu, simulated
        start_cpu = time.process_time()
        while True:
            clock.advance(TICK_S)
            simulated += TICK_S
            status = robot.poll()
            if status is not SkillStatus.RUNNING:
                cpu += time.process_time() - start_cpu
                return status

    def pick(oid: str) -> SnapResult:
        o = world.objects[oid]
        return SnapResult(oid, TargetType.OBJECT, o.class_id, (o.xy[0], o.xy[1], 0.0), False, 1.0, "bench")

    for oid in list(world.objects):
        lay = world.objects[oid].xy
        for skill in ("pick", "place"):
            t0 = clock()
            if skill == "pick":
                robot.pick(pick(oid))
            else:
                robot.place((*lay, 0.0))
            status = until_done()
            if status is SkillStatus.SUCCEEDED:
                durations[skill].append(clock() - t0)
            else:
                failures.append(f"{skill} {oid}: {robot.failure.value if robot.failure else '?'}")
                break
        progress(f"{oid}: picked and put back")
    ids = [o.id for o in world.on_table()]
    for i in range(stops):
        robot.pick(pick(str(rng.choice(ids))))
        for _ in range(int(rng.integers(3, 15))):  # a stop 0.3 to 1.4 s into the pick
            clock.advance(TICK_S)
            robot.poll()
        robot.stop()
        for _ in range(20):
            clock.advance(TICK_S)
            robot.poll()
        if robot.state.holding is not None:  # the stop came after the grasp: put it back
            held = robot.state.holding
            robot.place((*world.objects[held].xy, 0.0))
            until_done()
        progress(f"stop {i + 1}/{stops}")
    after = robot.stops
    steps = STEP_HZ * simulated
    return {
        "pick_s": _summary(durations["pick"]), "place_s": _summary(durations["place"]), "failures": failures,
        "stops": len(after), "stop_travel_m": _summary(after),
        "step_rate_hz": steps / cpu if cpu > 0 else None, "cpu_per_simulated_s": cpu / simulated if simulated else None,
    }  # fmt: skip


def _summary(values: list[float]) -> dict[str, float | int | None]:
    if not values:
        return {"n": 0, "median": None, "max": None}
    return {"n": len(values), "median": statistics.median(values), "max": max(values), "min": min(values)}
