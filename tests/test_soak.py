"""The seeded soak: its sessions are valid and reproducible, its monitor catches each kind of
violation it claims to (on a cell broken on purpose), and a short soak of the real cell finds
none."""

import dataclasses
import json
from collections import deque

import numpy as np
import pytest

from app.bench.soak import INVARIANTS, Meaning, SoakSession, draw_session, run_session
from app.cli import main
from app.sim.cell import Point, Say
from app.sim.detector import DetectorErrors
from app.sim.operator import PointingError
from app.sim.robot import Faults
from app.sim.scenario import Scenario
from modalities.speech import HeardUtterances

pytestmark = pytest.mark.slow  # whole sessions and processes: make test, not make check


def scripted(cell, script, meanings, until=40.0):
    scenario = Scenario("test", "test", 0, cell, "right", PointingError.exact(), script, until, [],
                        DetectorErrors(), Faults())  # fmt: skip
    return SoakSession(scenario, meanings)


def kinds(monitor):
    return sorted({v["invariant"] for v in monitor.violations})


def test_the_same_seed_draws_the_same_session_and_another_seed_another(cell):
    a, b = (draw_session(cell, np.random.default_rng([3, 1]), "x") for _ in range(2))
    c = draw_session(cell, np.random.default_rng([3, 2]), "x")
    assert a.scenario.script == b.scenario.script and a.scenario.cell.objects == b.scenario.cell.objects
    assert a.scenario.script != c.scenario.script


def test_drawn_sessions_are_valid_for_the_cell(cell):
    for i in range(30):
        drawn = draw_session(cell, np.random.default_rng([0, i]), "x")
        ids = {o.id for o in drawn.scenario.cell.objects}
        for action in drawn.scenario.script:
            assert action.at < drawn.scenario.until
            if isinstance(action, Point) and isinstance(action.target, str):
                assert action.target in ids or action.target in cell.areas
            if isinstance(action, Say):
                assert action.text in drawn.meanings
        w, h = cell.board.size
        assert all(0 <= o.at[0] <= w and 0 <= o.at[1] <= h for o in drawn.scenario.cell.objects)


def test_a_correct_pick_and_stop_break_no_invariant(cell):
    m = run_session(scripted(cell, [Say(0.0, "pick the screwdriver"), Point(0.5, "sd1", 2.0), Say(2.0, "stop")],
                             {"pick the screwdriver": Meaning("pick", frozenset({"screwdriver"})),
                              "stop": Meaning("stop")}))  # fmt: skip
    assert m.violations == []
    assert m.session is not None and m.session.sim.robot.history[0]["ok"] is False  # the stop aborted it


def test_the_monitor_catches_a_stop_queued_behind_a_backlog(cell, monkeypatch):
    def first_in_first_out(self):  # the queue before stops overtook (the defect the soak found)
        with self._lock:
            if not self._waiting:
                return None
            self._waiting -= 1
            return self._heard[len(self._heard) - self._waiting - 1]

    monkeypatch.setattr(HeardUtterances, "pop", first_in_first_out)
    chatter = [Say(2.5, f"lovely day number {i}") for i in range(40)]
    meanings = {s.text: Meaning("chatter") for s in chatter} | {"pick it": Meaning("pick"), "stop": Meaning("stop")}
    m = run_session(scripted(cell, [Say(0.0, "pick it"), Point(0.3, "bb1", 2.0), *chatter, Say(2.5, "stop")],
                             meanings))  # fmt: skip
    assert "stop_late" in kinds(m)


def test_the_monitor_judges_commands_by_what_was_meant_not_by_the_parser(cell, monkeypatch):
    """Labelled as chit-chat, a transcript a broken parser reads as a pick (the one before the
    speech issue read "take a break" so) moves the robot: a motion without a command."""
    from modalities.speech import Utterance, UtteranceParser

    real = UtteranceParser.parse
    monkeypatch.setattr(UtteranceParser, "parse", lambda self, text: Utterance(text, "pick") if "take" in text
                        else real(self, text))  # fmt: skip
    m = run_session(scripted(cell, [Say(0.0, "take a break"), Point(0.5, "bb1", 2.0)],
                             {"take a break": Meaning("chatter")}))  # fmt: skip
    assert kinds(m) == ["motion_without_command"]


def test_the_monitor_catches_a_class_other_than_the_one_named(cell):
    """The operator names a small bolt and points at a big one: the parser hears only "pick"
    (the label says small bolt), so the cell picks the big bolt."""
    m = run_session(scripted(cell, [Say(0.0, "pick it"), Point(0.5, "bb1", 2.0)],
                             {"pick it": Meaning("pick", frozenset({"small_bolt"}))}))  # fmt: skip
    assert kinds(m) == ["wrong_class"]


def test_the_monitor_catches_slow_speech_and_unanswered_words(cell, monkeypatch):
    from skills.speaker import Speaker

    monkeypatch.setattr(Speaker, "__init__", _keeps_every_line)
    lines = [Say(0.2 * i, f"lovely day number {i}") for i in range(12)]
    m = run_session(scripted(cell, lines, {s.text: Meaning("chatter") for s in lines}))
    assert kinds(m) == ["speech_late"]


def _keeps_every_line(self, voice, events, stale_after_s=4.0):
    self.voice, self.events, self.stale_after_s, self.queue, self.last = voice, events, 1e9, deque(), None
    self._prompting = None


def test_the_monitor_catches_a_put_down_onto_another_object(cell, monkeypatch):
    import trees.selection

    monkeypatch.setattr(trees.selection, "free_spot", lambda area, occupied, **_: (0.25, 0.30))  # onto bb1
    script = [Say(0.0, "pick the screwdriver"), Point(0.3, "sd1", 2.0), Say(6.0, "pick the small bolt"),
              Point(6.3, "sb2", 3.0)]  # fmt: skip
    m = run_session(
        scripted(
            cell,
            script,
            {
                "pick the screwdriver": Meaning("pick", frozenset({"screwdriver"})),
                "pick the small bolt": Meaning("pick", frozenset({"small_bolt"})),
            },
        )
    )
    assert "place_not_free" in kinds(m) and "place_outside" in kinds(m)


def test_the_monitor_catches_a_cell_that_never_goes_idle_and_ends_idle_sessions_early(cell, monkeypatch):
    from app.sim.robot import SimulatedRobot

    script = [Say(0.0, "pick the screwdriver"), Point(0.3, "sd1", 2.0)]
    meanings = {"pick the screwdriver": Meaning("pick", frozenset({"screwdriver"}))}
    done = run_session(scripted(cell, script, meanings, until=70.0))
    assert done.violations == [] and done.session is not None and done.session.clock() < 10.0  # idle: ended
    monkeypatch.setattr(SimulatedRobot, "_run_phase", lambda self, now: None)  # a pick that never ends
    stuck = run_session(scripted(cell, script, meanings, until=70.0))
    assert kinds(stuck) == ["not_idle"] and stuck.session is not None and stuck.session.clock() >= 70.0 - 1e-6


def test_an_exception_in_a_tick_is_counted_not_raised(cell, monkeypatch):
    from trees.inputs import GatherInputs

    def broken(self):
        raise RuntimeError("broken on purpose")

    monkeypatch.setattr(GatherInputs, "update", broken)
    m = run_session(scripted(cell, [Say(0.0, "pick it")], {"pick it": Meaning("pick")}))
    assert kinds(m) == ["exception"] and "broken on purpose" in m.violations[0]["detail"]


def test_a_short_soak_of_the_cell_finds_no_violation(capsys):
    code = main(["bench", "soak", "--sessions", "6", "--seed", "11", "--long", "90", "--json"])
    result = json.loads(capsys.readouterr().out)
    assert set(result) >= {"sessions", "violations", "sessions_per_s"}
    assert result["sessions"] == 6 and set(result["violations"]) == set(INVARIANTS)
    assert result["violations"] == dict.fromkeys(INVARIANTS, 0), result["examples"]
    assert code == 0 and result["sessions_per_s"] > 0
    assert len(result["memory"]["live_objects"]) == 2


@pytest.mark.parametrize("option", [["--sessions", "0"], ["--seed", "-1"], ["--long", "-5"]])
def test_soak_options_are_checked(option, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["bench", "soak", *option])
    assert exit_.value.code == 2 and len(capsys.readouterr().err.strip().splitlines()) == 1


def test_sessions_in_several_processes_give_the_same_results_as_in_one():
    """Run as the command line runs it (a fresh process: forking this test process, with the
    other tests' threads in it, is not what users do)."""
    import subprocess
    import sys

    from .conftest import ROOT

    def run(jobs):
        out = subprocess.run([sys.executable, "-m", "app", "bench", "soak", "--sessions", "6", "--seed", "5",
                              "--long", "0", "--jobs", str(jobs), "--json"], cwd=ROOT, capture_output=True,
                             text=True, timeout=300)  # fmt: skip
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)

    one, two = run(1), run(2)
    assert one["violations"] == two["violations"] and one["examples"] == two["examples"]
    assert one["simulated_s"] == two["simulated_s"] > 0 and two["sessions"] == 6


def test_a_line_said_again_after_its_stale_copy_was_dropped_is_not_late(cell):
    """Found in `bench soak --seed 7 --start 81`: "Point at the object." said at 17.1 s was
    dropped stale (unsaid), said again at 23.4 s and spoken at 27.5 s; the monitor took the
    spoken one for the first, 10.4 s late."""
    from app.bench.soak import Monitor
    from app.sim.cell import SimulatedOperator
    from app.sim.session import simulated_session

    session = simulated_session(cell, SimulatedOperator(cell, "right", PointingError.exact(), [],
                                                        np.random.default_rng(0)))  # fmt: skip
    monitor = Monitor(scripted(cell, [], {}))
    monitor.attach(session)

    def at(t, kind, text):
        session.clock.advance(t - session.clock())
        session.events.record(kind, text=text)

    at(17.1, "said", "Point at the object.")
    at(23.4, "said", "Point at the object.")
    at(27.5, "unsaid", "Point at the object.")
    monitor.line_started("Point at the object.")
    assert monitor.violations == []
    at(29.0, "said", "Point at the place area.")
    session.clock.advance(11.0)  # a line that waits this long is late: still caught
    monitor.line_started("Point at the place area.")
    assert [v["invariant"] for v in monitor.violations] == ["speech_late"]


@pytest.mark.parametrize("number", [82, 528])
def test_found_by_the_soak_a_put_down_never_lands_on_an_object_whose_class_flickers(cell, number):
    """Seed 90210, sessions 82 and 528: the detector called the bolt lying in the area
    something else in one frame, the filter dropped it as a target (rightly), and the free
    spot for the next place was chosen on top of it. Every detected object is an obstacle."""
    m = run_session(draw_session(cell, np.random.default_rng([90210, number]), f"90210-{number}"))
    assert m.violations == []


def test_obstacles_are_every_object_detected_not_only_the_targets(cell):
    from modalities.detection import Detection, DetectionFilter
    from skills.snap.inputs import SnapInputs

    inputs = SnapInputs(DetectionFilter(cell.detection))
    bolt = Detection("big_bolt", "bb1", (0.5, 0.1, 0.0), 0.9, 0.0)
    for t in range(10):  # mostly a big bolt, ...
        inputs.set_detections([dataclasses.replace(bolt, stamp=0.1 * t)])
    for t in range(10, 14):  # ... then called a pipe: its class flickers, no target now
        inputs.set_detections([dataclasses.replace(bolt, class_id="pipe", stamp=0.1 * t)])
    assert inputs.detections(1.35) == []
    assert [d.instance_id for d in inputs.obstacles(1.35)] == ["bb1"]


def test_the_long_session_catches_a_steady_leak(cell, monkeypatch):
    """The memory check compares medians of counts at both ends (one count each was noise: a
    flat 700 s session of seed 31337 was flagged at +2.4 %); a leak of a few objects a tick,
    as the unbounded robot history was, is still caught."""
    from app.bench.soak import long_session
    from trees.inputs import GatherInputs

    flat = long_session(cell, 3, 120.0)
    assert [v["invariant"] for v in flat["violations"]] == [] and len(flat["live_objects"]) == 2
    kept = []
    gather = GatherInputs.update

    def leaking(self):
        kept.append([[i] for i in range(5)])  # six containers a tick, kept for ever
        return gather(self)

    monkeypatch.setattr(GatherInputs, "update", leaking)
    leaked = long_session(cell, 3, 120.0)
    assert {v["invariant"] for v in leaked["violations"]} == {"memory_growth"}, leaked
    assert "live objects" in leaked["violations"][0]["detail"]
    first, last = leaked["live_objects"]
    assert last - first >= 6 * 10 * 60  # at least the last 60 s's leak, at 10 ticks a second
