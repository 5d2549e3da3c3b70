"""A live cell's recording replays exactly, whenever its inputs arrive: the inputs made on
other threads (a camera's, a recogniser's) wait at the gate for the next tick, and every node
of a tick reads one time. Found from outside: a live ``run`` recording replayed with 2271
differences in 1 of 4 tries ("the robot is not answering" at tick 32 where the live run had
nothing): what arrived while a tick ran was fed to the replay before that tick.

The live cell here is the live run's wiring on a manual clock: the simulated operator asks
for a pick by pointing; while the robot is polled, half-way through a tick, time passes and
another thread hears "stop" (as a recogniser's thread would). The control wires the same
cell without the gate and the tick clock, as the live run was wired before: its recording
does not replay, so the test can tell the two apart."""

import threading

import numpy as np
import pytest

from app.cell import CellConfig
from app.runtime.decision import build_decision_layer
from app.runtime.gate import InputGate
from app.runtime.observation import SessionObserver
from app.runtime.recording import SessionRecorder
from app.runtime.tick import TickClock, TickLoop
from app.sim.cell import Point, Say, SimulatedCell, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.replay import read_recording, replay
from skills.clock import ManualClock
from skills.events import EventLog
from skills.snap.factory import create_servers, operator_learning
from skills.speaker import ConsoleVoice, Speaker
from trees.ports import CellPorts

from .conftest import ROOT

CELL = ROOT / "config" / "cell.yaml"


class PollsLate:
    """The robot port of a busy cell: each poll takes ``poll_s`` of the clock, and the first
    poll after ``stop_at`` hears "stop" on another thread while the tick is under way."""

    def __init__(self, robot, clock, hear, stop_at, poll_s=0.03):
        self.inner, self.clock, self.hear, self.stop_at, self.poll_s = robot, clock, hear, stop_at, poll_s
        self.stopped_mid_tick = None

    def poll(self):
        status = self.inner.poll()
        self.clock.advance(self.poll_s)
        if self.stopped_mid_tick is None and self.clock() >= self.stop_at:
            self.stopped_mid_tick = self.clock()
            speaker = threading.Thread(target=self.hear, args=("stop", None))
            speaker.start()
            speaker.join()
        return status

    def __getattr__(self, name):
        return getattr(self.inner, name)


def live_session(path, gated):
    cell = CellConfig.load(CELL)
    clock = ManualClock()
    tick_clock = TickClock(clock) if gated else clock
    events = EventLog(tick_clock)
    script = [Say(0.0, "pick"), Point(0.5, "bb1", 3.0)]
    operator = SimulatedOperator(cell, "right", PointingError.exact(), script, np.random.default_rng(1))
    sim = SimulatedCell(cell, tick_clock, events, operator, rng=np.random.default_rng(1))
    gate = InputGate(sim.inputs, sim.hearing, clock)
    recorder = SessionRecorder(path, {"kind": "run", "cell": str(CELL)}, {"cell.yaml": CELL}, clock=tick_clock)
    robot = PollsLate(sim.robot, clock, gate.hear if gated else sim.hearing.hear, stop_at=4.0)
    speaker = Speaker(ConsoleVoice(clock), events)
    learning = operator_learning(cell)
    servers = create_servers(cell, sim.inputs, tick_clock, learning)
    ports = CellPorts(cell, tick_clock, events, sim.inputs, servers, recorder.robot(robot), speaker,
                      learning)  # fmt: skip
    tree = build_decision_layer(cell, ports)
    recorder.attach(SessionObserver(cell, tick_clock, sim.inputs).attach(tree, events), sim.inputs, sim.hearing)
    loop = TickLoop(tree, cell.dialogue.tick_hz, speaker.poll, admit=gate.admit if gated else None,
                    clock=tick_clock if gated else None)  # fmt: skip
    for _ in range(100):  # 10 s: 3 camera frames, then a tick
        for _ in range(3):
            clock.advance(1 / 30)
            sim.step()
        loop.tick()
        speaker.poll()
    recorder.close()
    return robot, events


@pytest.mark.parametrize("gated", [True, False], ids=["gated", "control: ungated"])
def test_a_stop_heard_half_way_through_a_tick_replays_exactly(tmp_path, gated):
    path = tmp_path / "live.mcap"
    robot, events = live_session(path, gated)
    assert robot.stopped_mid_tick is not None  # the pick was under way when "stop" came
    assert any(e.kind == "decision" and e.fields.get("stop") for e in events.events)
    recording = read_recording(path)
    result = replay(recording, CellConfig.load(CELL))
    if not gated:
        assert result.differences, "the control should not replay: it cannot tell the wirings apart"
        return
    assert result.ticks == 100 and result.differences == []
    order = [(topic, m) for topic, m in recording.messages if topic in ("/inputs/heard", "/tree/tick")]
    heard = next(i for i, (topic, m) in enumerate(order) if topic == "/inputs/heard" and m["text"] == "stop")
    before = order[heard - 1][1]
    assert before["t"] < robot.stopped_mid_tick  # the tick it came in recorded before it ...
    assert order[heard][1]["at"] == pytest.approx(robot.stopped_mid_tick)  # ... stamped when it was heard
    ran = next(m for topic, m in order[heard + 1 :] if topic == "/tree/tick")
    assert ran["t"] >= robot.stopped_mid_tick  # ... and the next tick the first to see it


def test_the_tick_clock_holds_one_time_on_the_ticking_thread_only():
    clock = ManualClock(1.23456)
    tick_clock = TickClock(clock)
    seen = {}
    with tick_clock.tick() as t:
        assert t == 1.2346 and t >= clock()  # rounded up to what the recording keeps
        clock.advance(0.5)
        assert tick_clock() == t  # the whole tick reads one time
        other = threading.Thread(target=lambda: seen.setdefault("other", tick_clock()))
        other.start()
        other.join()
    assert seen["other"] == pytest.approx(1.73456)  # a camera's thread stamps with the time now
    assert tick_clock() == pytest.approx(1.73456)  # after the tick: the time now


def test_the_gate_lets_inputs_in_at_admit_in_the_order_they_came():
    cell = CellConfig.load(CELL)
    clock = ManualClock(2.0)
    events = EventLog(clock)
    operator = SimulatedOperator(cell, "right", PointingError.exact(), [], np.random.default_rng(1))
    sim = SimulatedCell(cell, clock, events, operator, rng=np.random.default_rng(1))
    gate = InputGate(sim.inputs, sim.hearing, clock)
    detections = sim.detector.detect(2.0)
    writer = threading.Thread(target=lambda: (gate.set_operator(0), gate.set_detections(detections, 2.0),
                                              gate.hear("pick", 0.9)))  # fmt: skip
    writer.start()
    writer.join()
    clock.advance(0.07)  # let in at the next tick
    assert sim.inputs.operator is None and sim.inputs.detections(clock()) == [] and sim.utterances.pop() is None
    taps = []
    sim.inputs.taps.append(lambda kind, value: taps.append(kind))
    sim.hearing.taps.append(lambda text, confidence, at: taps.append(("heard", text, at)))
    assert gate.admit() == 3 and gate.admit() == 0
    assert taps == ["operator", "detections", ("heard", "pick", 2.0)]  # in order; heard when it was said
    assert sim.inputs.operator == 0 and {d.instance_id for d in sim.inputs.detections(clock())} == {
        d.instance_id for d in detections
    }
