"""A simulated session: the decision layer ticking over a simulated cell's ports on a manual
clock.

The camera runs at ``FPS`` and the tree at the cell's ``dialogue.tick_hz``; everything
advances on the session's manual clock, so a scenario runs as fast as the machine allows and
the same seed gives the same run. Watch the ticks with ``session.tree``'s post-tick handlers.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import py_trees

from app.cell import CellConfig
from app.runtime.decision import build_decision_layer
from app.runtime.observation import SessionObserver
from app.runtime.recording import SessionRecorder
from app.sim.cell import SimulatedCell, SimulatedOperator
from app.sim.detector import DetectorErrors
from app.sim.robot import Faults
from modalities.workplane import Workplane
from skills.clock import ManualClock
from skills.events import EventLog
from skills.snap.factory import create_servers, operator_learning
from skills.speaker import ConsoleVoice, Speaker, Voice
from trees.ports import CellPorts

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
) -> SimulatedSession:
    """The whole simulated cell with the decision layer set up on it (its event log keeps
    ``keep_events`` events, None: all), recorded by ``recorder`` when given. Its ``observer``
    gives each tick, seen from outside, to its sinks (a viewer)."""
    clock = ManualClock()
    events = EventLog(clock, keep=keep_events)
    sim = SimulatedCell(
        cell, clock, events, operator, bystanders=bystanders, detector_errors=detector_errors, faults=faults,
        rng=np.random.default_rng(seed), workplane=workplane,
    )  # fmt: skip
    speaker = Speaker(voice or ConsoleVoice(clock), events)
    learning = operator_learning(cell)
    servers = create_servers(cell, sim.inputs, clock, learning)
    if recorder is not None:
        recorder.clock = clock
    robot = recorder.robot(sim.robot) if recorder is not None else sim.robot
    ports = CellPorts(cell, clock, events, sim.utterances, sim.inputs, servers, robot, speaker, learning)
    tree = build_decision_layer(cell, ports)
    observer = SessionObserver(cell, clock, sim.inputs, sim.perception).attach(tree, events)
    if recorder is not None:
        recorder.attach(observer, sim.inputs, sim.hearing)
    return SimulatedSession(cell, clock, events, sim, ports, tree, observer)
