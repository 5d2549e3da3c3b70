"""Per-operator pointing calibration: the fit, the operator file, the dialogue, and the
correction where gestures enter selection."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from app.cell import CellConfig
from app.evaluation.pointer import Pointer
from app.runtime.operator_calibration import plan, prompt
from app.sim.operator import PointingError
from modalities.pointing_calibration import SPOTS, ArmGestures, OperatorCalibration, fit_arm
from modalities.schema import ConfigError
from modalities.workplane import Workplane

from .conftest import ROOT


def gestures(truth_to_measured, spread=0.0, seed=0, per_spot=3) -> ArmGestures:
    """Held gestures at the calibration spots, measured as ``truth_to_measured`` maps them."""
    rng = np.random.default_rng(seed)
    g = ArmGestures()
    for spot in SPOTS:
        for _ in range(per_spot):
            m = np.asarray(truth_to_measured(np.asarray(spot))) + rng.normal(0, spread, 2)
            g.add(spot, (float(m[0]), float(m[1])), 0.003)
    return g


def test_a_constant_shift_is_fitted_as_an_offset_and_taken_out():
    c = fit_arm(gestures(lambda t: t + np.array([0.03, -0.02]), spread=0.002))
    assert c.model in ("offset", "affine")
    assert np.allclose(c.correct((0.43, 0.28)), (0.40, 0.30), atol=0.003)
    assert c.residual_cm < 0.5


def test_an_overshoot_growing_with_distance_needs_the_affine_map():
    operator = np.array([0.40, 0.85])
    c = fit_arm(gestures(lambda t: t + 0.12 * (t - operator), spread=0.002))  # 12 % too far, from where they stand
    assert c.model == "affine"
    far = operator + 1.12 * (np.array([0.20, 0.10]) - operator)
    assert np.allclose(c.correct(tuple(far)), (0.20, 0.10), atol=0.003)


def test_no_bias_keeps_the_points_as_they_are():
    c = fit_arm(gestures(lambda t: t, spread=0.004, seed=3))
    assert c.model == "none"
    assert c.correct((0.3, 0.2)) == (0.3, 0.2)


def test_the_spread_left_is_the_quick_gestures_after_the_correction():
    g = gestures(lambda t: t + np.array([0.02, 0.0]), spread=0.001)
    rng = np.random.default_rng(1)
    for spot in SPOTS:  # as at work: 2 cm of scatter per gesture
        for _ in range(3):
            m = np.asarray(spot) + np.array([0.02, 0.0]) + rng.normal(0, 0.02, 2)
            g.add(spot, (float(m[0]), float(m[1])), 0.003, held=False)
    c = fit_arm(g)
    assert 0.015 < c.pointing.gesture_sd_m < 0.025  # the quick gestures' 2 cm, not the held ones' 1 mm


def test_too_few_spots_are_refused():
    g = ArmGestures()
    g.add((0.1, 0.1), (0.11, 0.1), 0.003)
    g.add((0.5, 0.1), (0.51, 0.1), 0.003)
    with pytest.raises(ValueError, match="3 spots or more"):
        fit_arm(g)


def test_the_operator_file_reads_back_what_was_written(tmp_path):
    cal = OperatorCalibration("ann", {"right": fit_arm(gestures(lambda t: t * 1.05 + [0.01, 0.0], spread=0.002))})
    path = cal.save(tmp_path / "ann.yaml")
    back = OperatorCalibration.load(path)
    assert back.name == "ann" and set(back.arms) == {"right"}
    assert np.allclose(back.correct("right", (0.3, 0.2)), cal.correct("right", (0.3, 0.2)), atol=1e-4)
    assert back.correct("left", (0.3, 0.2)) == (0.3, 0.2)  # an arm not calibrated is used as it is
    assert "corrected = matrix @ gestured + offset" in path.read_text()


@pytest.mark.parametrize(
    ("text", "where"),
    [
        ("name: a\narms:\n  middle: {gesture_sd: 0.01, sample_sd: 0.01}\n", "3:11: key 'arms.middle'"),
        ("name: a\narms:\n  right: {matrix: [[1, 0]], gesture_sd: 0.01, sample_sd: 0.01}\n", "arms.right.matrix"),
        ("name: a\narms:\n  right: {matrix: [[0, 0], [0, 0]], gesture_sd: 0.01, sample_sd: 0.01}\n", "determinant"),
        ("name: a\narms:\n  right: {gesture_sd: -1, sample_sd: 0.01}\n", "arms.right.gesture_sd"),
        ("name: a\narms: {}\n", "at least one arm"),
        ("name: a\narms:\n  right: {gesture_sd: 0.01, sample_sd: 0.01, offset: [2, 0]}\n", "arms.right.offset"),
    ],
)
def test_a_wrong_operator_file_is_one_error_naming_the_key(tmp_path, text, where):
    path = tmp_path / "op.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        OperatorCalibration.load(path)
    assert where in str(err.value) and str(path) in str(err.value)


def test_the_dialogue_asks_each_spot_with_each_arm_careful_then_quick():
    asks = plan(["right", "left"])
    assert len(asks) == 2 * len(SPOTS) * 4
    assert [a.careful for a in asks[:4]] == [True, True, False, False]
    assert prompt(asks[0]) == "With your right hand, point at target 1 and hold it."
    assert "as you would at work" in prompt(asks[2])


@pytest.mark.slow
def test_calibrate_operator_with_the_simulated_operator_writes_a_file_that_takes_out_most_of_the_bias(tmp_path):
    out = tmp_path / "sim_ann.yaml"
    command = [sys.executable, "-m", "app", "calibrate", "operator", "--name", "Sim Ann", "--sim", "--out", str(out),
               "--json"]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["file"] == str(out) and set(report["arms"]) == {"right", "left"}
    for arm, r in report["arms"].items():
        assert len(r["spots"]) == len(SPOTS), arm
        assert r["residual_cm"] < r["before_cm"] / 2, arm  # the paper's bias: 3 and 7 cm before
    assert OperatorCalibration.load(out).name == "Sim Ann"


def test_calibrate_operator_needs_a_workplane_with_a_camera_and_says_so(tmp_path):
    done = subprocess.run([sys.executable, "-m", "app", "calibrate", "operator", "--name", "x", "--camera",
                           f"folder:{tmp_path}"], capture_output=True, text=True, cwd=ROOT, timeout=60)  # fmt: skip
    assert done.returncode == 2 and "--workplane is needed with --camera" in done.stderr
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_the_correction_is_applied_where_gestures_enter_and_only_to_the_operator(cell):
    """The simulated operator with the paper's left-hand bias, held pointing: the corrected
    points land on the targets (P1's, which the calibration did not see)."""
    from app.sim.operator_calibration import simulated

    truth = Workplane.from_corners(cell.camera.camera_from_workplane.apply(cell.board.corners_workplane))
    error = PointingError.paper("left", cell.operator.handedness)
    cal = simulated(cell, {"left": error}, seed=5, workplane=truth).fit("ann")
    targets = [(0.25, 0.15), (0.55, 0.42), (0.70, 0.15)]
    errors = {}
    for name, c in [("raw", cell), ("corrected", dataclasses.replace(cell, calibration=cal))]:
        pointer = Pointer(c, truth, np.random.default_rng(7))
        per_target = []
        for t in targets:
            points = pointer.gesture("left", t, error.held(), 30)
            inputs = [p for p in pointer.inputs.gestures_since(-1, ["left"])]
            assert inputs[-1].xy == points[-1].xy  # what selection reads is what the frame shows
            per_target.append(np.mean([np.hypot(p.xy[0] - t[0], p.xy[1] - t[1]) for p in points]))
        errors[name] = float(np.mean(per_target))
    assert errors["raw"] > 0.05 and errors["corrected"] < 0.02, errors


def test_a_scenario_and_the_cell_file_name_the_operator_file(tmp_path):
    from app.sim.scenario import load_scenario

    cal = OperatorCalibration("ann", {"right": fit_arm(gestures(lambda t: t + np.array([0.02, 0.0]), spread=0.002))})
    cal.save(tmp_path / "ann.yaml")
    text = (ROOT / "tests/scenarios/contract_example.yaml").read_text()
    scenario_file = tmp_path / "s.yaml"
    scenario_file.write_text(text.replace("  hand: right\n", "  hand: right\n  calibration: ann.yaml\n", 1))
    assert load_scenario(scenario_file).cell.calibration.name == "ann"
    scenario_file.write_text(text.replace("  hand: right\n", "  hand: right\n  calibration: nobody.yaml\n", 1))
    with pytest.raises(ConfigError, match=r"operator\.calibration"):
        load_scenario(scenario_file)
    cell_text = (ROOT / "config/cell.yaml").read_text()
    (tmp_path / "cell.yaml").write_text(cell_text.replace("  hold: 1.0", "  calibration: ann.yaml\n  hold: 1.0", 1))
    assert CellConfig.load(tmp_path / "cell.yaml").calibration.arms["right"].model in ("offset", "affine")


def test_a_dialogue_nobody_answers_skips_every_target_says_so_and_fits_nothing():
    from app.runtime.operator_calibration import CalibrationDialogue
    from skills.clock import ManualClock
    from skills.events import EventLog
    from skills.snap.inputs import SnapInputs
    from skills.speaker import ConsoleVoice, Speaker

    clock = ManualClock()
    events = EventLog(clock)
    dialogue = CalibrationDialogue(SnapInputs(), Speaker(ConsoleVoice(clock), events), clock, events, ["right"],
                                   timeout_s=0.5)  # fmt: skip
    ticks = 0
    while not dialogue.step():
        clock.advance(0.1)
        ticks += 1
        assert ticks < 10_000
    skipped = [e for e in events.of("calibration") if "skipped" in e.fields]
    assert len(skipped) == len(dialogue.asks) and "I did not see you hold it. Next one." in [
        e.fields["text"] for e in events.of("said")]  # fmt: skip
    with pytest.raises(ValueError, match="3 spots or more"):
        dialogue.fit("nobody")
