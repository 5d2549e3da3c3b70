"""A session: the decision layer ticking over a cell's ports on a clock.

With a simulated cell the camera runs at ``fps`` and the tree at the cell's
``dialogue.tick_hz``; everything advances on the session's manual clock, so a scenario runs
as fast as the machine allows and the same seed gives the same run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import py_trees

from app.sim.cell import SimulatedCell, SimulatedOperator
from app.sim.detector import DetectorErrors
from app.sim.robot import Faults
from modalities.cell import CellConfig
from modalities.workplane import Workplane
from skills.clock import ManualClock
from skills.events import EventLog
from skills.snap.factory import create_servers
from skills.speaker import ConsoleVoice, Speaker, Voice
from trees.behaviours import init_blackboard
from trees.ports import CellPorts
from trees.root import create_root
from trees.snap import snap_blackboard

FPS = 30.0


@dataclass
class SimulatedSession:
    cell: CellConfig
    clock: ManualClock
    events: EventLog
    sim: SimulatedCell
    ports: CellPorts
    root: py_trees.behaviour.Behaviour

    def run_until(self, t_end: float, on_tick: Callable[[SimulatedSession], None] | None = None) -> None:
        """Step the cell every frame and tick the tree at its rate until ``t_end`` seconds."""
        frames_per_tick = max(1, round(FPS / self.cell.dialogue.tick_hz))
        frame = 0
        while self.clock() < t_end - 1e-9:
            self.sim.step()
            if frame % frames_per_tick == 0:
                self.root.tick_once()
                if on_tick is not None:
                    on_tick(self)
            self.ports.speaker.poll()
            frame += 1
            self.clock.advance(1.0 / FPS)


def simulated_session(
    cell: CellConfig,
    operator: SimulatedOperator,
    *,
    voice: Voice | None = None,
    detector_errors: DetectorErrors | None = None,
    faults: Faults | None = None,
    seed: int = 0,
    workplane: Workplane | None = None,
) -> SimulatedSession:
    """The whole simulated cell with the decision layer set up on it."""
    py_trees.blackboard.Blackboard.clear()
    clock = ManualClock()
    events = EventLog(clock)
    sim = SimulatedCell(
        cell, clock, events, operator, detector_errors=detector_errors, faults=faults, rng=np.random.default_rng(seed),
        workplane=workplane,
    )  # fmt: skip
    servers = create_servers(cell, sim.inputs, clock, areas=sim.world.areas)
    speaker = Speaker(voice or ConsoleVoice(clock), events)
    ports = CellPorts(cell, clock, events, sim.utterances, sim.inputs, servers, sim.robot, speaker, sim.world.areas)
    init_blackboard()
    snap_blackboard("session")
    root = create_root(cell, clock)
    py_trees.trees.setup(root, ports=ports, snap_servers=servers)
    return SimulatedSession(cell, clock, events, sim, ports, root)
