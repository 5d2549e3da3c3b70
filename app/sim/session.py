"""A simulated session: the decision layer ticking over a simulated cell's ports on a manual
clock.

The camera runs at ``FPS`` and the tree at the cell's ``dialogue.tick_hz``; everything
advances on the session's manual clock, so a scenario runs as fast as the machine allows and
the same seed gives the same run. Watch the ticks with ``session.tree``'s post-tick handlers.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import py_trees

from app.cell import CellConfig
from app.runtime.assembly import CellFront, assemble
from app.runtime.observation import SessionObserver
from app.runtime.recording import SessionRecorder
from app.sim.cell import SimulatedCell, SimulatedOperator
from app.sim.detector import DetectorErrors
from app.sim.robot import Faults
from modalities.workplane import Workplane
from skills.clock import ManualClock
from skills.events import EventLog
from skills.speaker import ConsoleVoice, Voice
from trees.ports import CellPorts, SnapServerPort

FPS = 30.0


@dataclass
class SimulatedSession:
    cell: CellConfig
    clock: ManualClock
    events: EventLog
    sim: SimulatedCell
    ports: CellPorts
    tree: py_trees.trees.BehaviourTree
    observer: SessionObserver

    def in_real_time(self) -> None:
        """From now on each tick waits until the wall clock catches up with the session's (a
        session that can be watched as it happens: ``--speed realtime``)."""
        start_wall, start_sim = time.perf_counter(), self.clock()

        def wait(_: py_trees.trees.BehaviourTree) -> None:
            lag = (self.clock() - start_sim) - (time.perf_counter() - start_wall)
            if lag > 0:
                time.sleep(lag)

        self.tree.add_post_tick_handler(wait)

    def close(self) -> None:
        """The session is over: the simulated cell's physics world goes (read its report first)."""
        self.sim.close()

    def run_until(self, t_end: float) -> None:
        """Step the cell every frame and tick the tree at its rate until ``t_end`` seconds."""
        frames_per_tick = max(1, round(FPS / self.cell.dialogue.tick_hz))
        frame = 0
        while self.clock() < t_end - 1e-9:
            self.sim.step()
            if frame % frames_per_tick == 0:
                self.tree.tick()
            self.ports.speaker.poll()
            frame += 1
            self.clock.advance(1.0 / FPS)


def simulated_session(
    cell: CellConfig,
    operator: SimulatedOperator,
    *,
    bystanders: Sequence[SimulatedOperator] = (),
    voice: Voice | None = None,
    detector_errors: DetectorErrors | None = None,
    faults: Faults | None = None,
    seed: int = 0,
    workplane: Workplane | None = None,
    keep_events: int | None = None,
    recorder: SessionRecorder | None = None,
    servers: Callable[[CellFront], Mapping[str, SnapServerPort]] | None = None,
    rendered: bool = False,
) -> SimulatedSession:
    """The whole simulated cell with the decision layer set up on it (its event log keeps
    ``keep_events`` events, None: all), recorded by ``recorder`` when given. Its ``observer``
    gives each tick, seen from outside, to its sinks (a viewer). ``servers`` makes the snap
    servers on the cell's inputs (default: the cell's own, in process). ``rendered``: the
    objects are found in rendered pixels (see :class:`~app.sim.cell.SimulatedCell`)."""
    clock = ManualClock()
    events = EventLog(clock, keep=keep_events)
    sim = SimulatedCell(
        cell, clock, events, operator, bystanders=bystanders, detector_errors=detector_errors, faults=faults,
        rng=np.random.default_rng(seed), workplane=workplane, rendered=rendered,
    )  # fmt: skip
    chosen = None if servers is None else servers(sim.front)
    assembled = assemble(sim.front, robot=sim.robot, voice=voice or ConsoleVoice(clock), servers=chosen,
                         recorder=recorder)  # fmt: skip
    return SimulatedSession(cell, clock, events, sim, assembled.ports, assembled.tree, assembled.observer)
