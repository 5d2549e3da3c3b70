"""The cell learns its operator's pointing from the picks they let finish: bounded, forgetting
what is older than its window, back to the prior at once, saved only when asked for; exact
pointing on the demo's 10 cm layout stops being asked about once a few picks are confirmed."""

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.sim.cell import Point, Say, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.session import simulated_session
from modalities.pointing_calibration import ArmCorrection, OperatorCalibration, PointingModel
from skills.snap.learning import MAX_OFFSET_M, MAX_SPREAD_M, MIN_SPREAD_M, WINDOW, OperatorLearning

from .conftest import ROOT

pytestmark = pytest.mark.slow  # whole sessions and processes: make test, not make check

PRIOR = PointingModel(0.04, 0.01)
board = st.tuples(st.floats(0.0, 0.8), st.floats(0.0, 0.6))


def learner():
    return OperatorLearning(lambda arm: PRIOR)


def test_before_any_label_it_is_the_prior_and_a_steady_offset_is_learned():
    learning = learner()
    assert learning.pointing("right") == PRIOR and learning.offset("right") == (0.0, 0.0)
    rng = np.random.default_rng(0)
    for _ in range(WINDOW):
        meant = tuple(rng.uniform([0.1, 0.1], [0.7, 0.5]))
        learning.learn("right", (meant[0] - 0.03 + rng.normal(0, 0.005), meant[1] + rng.normal(0, 0.005)), meant)
    dx, dy = learning.offset("right")
    assert 0.025 < dx < 0.03 and abs(dy) < 0.005  # shrunk a little towards none
    assert learning.pointing("right").gesture_sd_m < 0.025 < PRIOR.gesture_sd_m  # the scatter was 5 mm
    assert learning.pointing("left") == PRIOR and learning.offset("left") == (0.0, 0.0)  # per arm
    learning.forget()
    assert learning.pointing("right") == PRIOR and learning.offset("right") == (0.0, 0.0)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(board, board), max_size=3 * WINDOW))
def test_whatever_the_labels_the_estimate_stays_within_its_bounds(labels):
    learning = learner()
    for gestured, meant in labels:
        learning.learn("right", gestured, meant)
    assert math.hypot(*learning.offset("right")) <= MAX_OFFSET_M + 1e-12
    assert MIN_SPREAD_M <= learning.pointing("right").gesture_sd_m <= MAX_SPREAD_M
    assert len(learning.labels("right")) <= WINDOW


near = st.tuples(board, st.tuples(st.floats(-0.1, 0.1), st.floats(-0.1, 0.1))).map(
    lambda g: (g[0], (g[0][0] + g[1][0], g[0][1] + g[1][1]))
)  # a gesture and the spot meant, at most 14 cm apart: every one a label


@settings(max_examples=50, deadline=None)
@given(st.lists(near, max_size=WINDOW), st.lists(near, min_size=WINDOW, max_size=WINDOW))
def test_what_is_older_than_the_window_is_forgotten(old, new):
    learning, fresh = learner(), learner()
    for gestured, meant in old:
        learning.learn("right", gestured, meant)
    for gestured, meant in new:
        learning.learn("right", gestured, meant)
        fresh.learn("right", gestured, meant)
    assert learning.labels("right") == fresh.labels("right")
    assert learning.offset("right") == fresh.offset("right")
    assert learning.pointing("right") == fresh.pointing("right")


def test_a_selection_far_from_the_gesture_is_not_a_label_and_nonsense_is_refused():
    learning = learner()
    learning.learn("right", (0.10, 0.10), (0.60, 0.50))  # not the operator's error: a pick not meant
    assert learning.labels("right") == ()
    with pytest.raises(ValueError, match="finite"):
        learning.learn("right", (math.nan, 0.1), (0.1, 0.1))


def test_what_was_learned_is_an_operator_file_on_top_of_the_calibration_it_started_from(tmp_path):
    right = ArmCorrection("affine", ((1.02, 0.01), (0.0, 0.97)), (-0.01, 0.02), PointingModel(0.021, 0.004))
    left = ArmCorrection("offset", ((1.0, 0.0), (0.0, 1.0)), (0.05, 0.0), PointingModel(0.03, 0.004))
    start = OperatorCalibration("alice", {"right": right, "left": left})
    learning = OperatorLearning(lambda arm: start.arms[arm].pointing)
    for x in (0.2, 0.4, 0.6):
        learning.learn("right", (x - 0.02, 0.3), (x, 0.3))
    loaded = OperatorCalibration.load(learning.calibration("alice", start).save(tmp_path / "a.yaml", made_by="a test"))
    dx, dy = learning.offset("right")
    assert loaded.name == "alice" and loaded.arms["right"].model == "affine"
    assert loaded.arms["right"].matrix == right.matrix  # the correction it started from, shifted
    assert loaded.arms["right"].offset == pytest.approx((-0.01 + dx, 0.02 + dy), abs=1e-5) and dx > 0.01
    assert loaded.arms["right"].pointing.gesture_sd_m == pytest.approx(learning.pointing("right").gesture_sd_m,
                                                                       abs=1e-5)  # fmt: skip
    assert loaded.arms["left"].offset == left.offset and loaded.arms["left"].pointing == left.pointing  # untouched
    assert "a test" in (tmp_path / "a.yaml").read_text(encoding="utf-8")


def _questions_per_round(cell, rounds=6):
    script, t = [], 0.0
    for obj in ["bb1", "bb2", "bb3", "sd1", "sb2", "sb3"][:rounds]:
        script += [Say(t, "pick"), Point(t + 0.5, obj, 3.0), Say(t + 7.0, "place"), Point(t + 7.5, "left_area", 2.5)]
        t += 14.0
    operator = SimulatedOperator(cell, "right", PointingError.exact(), script, np.random.default_rng(1))
    session = simulated_session(cell, operator, seed=1)
    session.run_until(t + 2)
    asked = [0] * rounds
    for e in session.events.of("question"):
        asked[int(e.t // 14.0)] += 1
    picked = [h["target"] for h in session.sim.robot.history if h["skill"] == "pick"]
    return asked, picked, session


def test_exact_pointing_on_the_10_cm_layout_is_no_longer_asked_about_after_a_few_confirmed_picks(cell):
    """Found from outside: the default cell asked about every pick by pointing on its own
    10 cm layout (the uncalibrated spread never let the posterior reach 0.99)."""
    asked, picked, session = _questions_per_round(cell)
    assert picked == ["bb1", "bb2", "bb3", "sd1", "sb2", "sb3"]  # every one the one meant
    assert asked[0] == 1 and asked[-2:] == [0, 0], asked  # asked at first, not once it has learned
    assert session.ports.learning.pointing("right").gesture_sd_m < cell.snap.pointing.gesture_sd_m
    off = dataclasses.replace(cell, snap=dataclasses.replace(cell.snap, learn=False))
    asked_off, picked_off, _ = _questions_per_round(off)
    assert picked_off == picked and asked_off == [1] * 6  # the control: without learning, every pick asks


def test_run_saves_what_it_learned_only_to_a_new_file(tmp_path):
    out = tmp_path / "learned.yaml"
    script = "pick @bb1\nsleep 5\nplace @left_area\nsleep 6\n"
    run = [sys.executable, "-m", "app", "run", "--camera", "sim", "--speech", "text", "--pointing", "exact",
           "--idle", "0", "--record", "none", "--save-operator", str(out)]  # fmt: skip
    result = subprocess.run(run, input=script, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "right arm from 1 pick" in result.stderr and OperatorCalibration.load(out).arms["right"].model == "offset"
    again = subprocess.run(run, input=script, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert again.returncode == 2 and "exists; expected a new file" in again.stderr


def test_the_learning_bench_shows_fewer_questions_with_learning(capsys):
    from app.cli import main

    assert main(["bench", "learning", "--seeds", "1", "--json"]) == 0
    import json

    rows = {(r["pointing"], r["hand"], r["learn"]): r for r in json.loads(capsys.readouterr().out)["rows"]}
    assert set(rows) == {(k, h, learn) for k, h in (("exact", "right"), ("paper", "right"), ("paper", "left"))
                         for learn in (False, True)}  # fmt: skip
    assert rows["exact", "right", True]["asked_from_6th"] < rows["exact", "right", False]["asked_from_6th"]
    assert all(r["wrong"] == 0 and r["picks"] == 12 for r in rows.values())


def test_save_operator_writes_nothing_when_nothing_was_learned(cell, tmp_path, capsys):
    """The two paths where --save-operator has nothing to write: learning off, or no pick
    by pointing confirmed; each says so and leaves no file."""
    from app.cli.run import save_learned
    from skills.snap.factory import operator_learning

    out = tmp_path / "op.yaml"
    save_learned(None, cell, out)
    assert "snap.learn is off" in capsys.readouterr().err and not out.exists()
    save_learned(operator_learning(cell), cell, out)
    assert "no pick by pointing was confirmed" in capsys.readouterr().err and not out.exists()
