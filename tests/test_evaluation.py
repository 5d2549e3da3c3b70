"""The evaluation protocols and the pointing model's fit, on small runs."""

import numpy as np
import pytest

from app.cli.evaluate import summary
from app.evaluation import protocols
from app.evaluation.fit import combine, fit, loss, surrogate
from app.evaluation.report import verdicts, wilson, write
from app.sim.operator import PointingError

pytestmark = pytest.mark.slow  # whole sessions and processes: make test, not make check


@pytest.fixture(scope="module")
def planes(cell):
    return protocols.workplanes(cell, np.random.default_rng(0))


def quiet(_label):
    return None


def test_both_workplane_definitions_are_close_to_the_truth(cell, planes):
    truth = cell.camera.camera_from_workplane.apply(cell.board.corners_workplane)
    for plane in planes.values():
        assert np.linalg.norm(plane.corners_camera - truth, axis=1).max() < 0.006


def test_p1_with_exact_pointing_measures_only_the_pipeline(cell, planes):
    r = protocols.p1(cell, "right", PointingError.exact(), np.random.default_rng(1), planes, quiet, samples=10)
    assert r["mean_cm"] < 0.3 and r["std_cm"] < 0.3
    assert abs(r["aruco_minus_clicked_cm"]) < 0.2
    assert len(r["targets"]) == 10


def test_p1_sees_the_bias_of_the_paper_model(cell, planes):
    import dataclasses

    error = dataclasses.replace(PointingError.paper("left"), gesture_sd_m=0.0, noise_m=0.0)
    r = protocols.p1(cell, "left", error, np.random.default_rng(1), planes, quiet, samples=10)
    expected = np.mean([np.linalg.norm(error.bias(cell.operator, "left", t)) * 100 for t in protocols.P1_TARGETS])
    assert r["mean_cm"] == pytest.approx(expected, abs=0.2)


def test_p2_and_p3_with_exact_pointing_succeed(cell, planes):
    r2 = protocols.p2(
        cell, "right", PointingError.exact(), np.random.default_rng(2), planes["aruco"], quiet, selections=1
    )
    for side in ("40", "20", "10", "4"):
        assert r2["rates"][side] == {"B1": 1.0, "B2": 1.0, "B3": 1.0, "B4": 1.0}
    r3 = protocols.p3(cell, "left", PointingError.exact(), np.random.default_rng(3), planes["aruco"], quiet, gestures=1)
    assert r3["rates"]["20"] == 1.0 and r3["rates"]["10"] == 1.0 and r3["rates"]["5"] > 0.95
    results = {"seed": 0, "hands": ["right"], "p2": {"right": r2}, "p3": {"left": r3}}
    s = summary(results)
    assert set(s["p3"]["left"]) == {"20", "10", "5"} and 0 <= s["p3"]["left"]["5"] <= 1
    assert set(s["p2"]["right"]["small_spacing"]) == {"B1", "B2", "B3", "B4"}


def test_report_writes_markdown_with_the_papers_figures_and_plots(cell, planes, tmp_path):
    r1 = protocols.p1(cell, "right", PointingError.paper("right"), np.random.default_rng(1), planes, quiet, samples=5)
    results = {"seed": 0, "hands": ["right"], "p1": {"right": r1}}
    files = write(results, tmp_path, {"right": PointingError.paper("right").__dict__})
    text = (tmp_path / "report.md").read_text()
    assert "3.0-3.3" in text and f"{r1['mean_cm']:.2f}" in text
    assert {f.name for f in files} >= {"report.md", "p1_error_per_target.png", "p1_offsets.png"}
    assert all(f.stat().st_size > 1000 for f in files)


def test_the_p1_offsets_legend_covers_no_label_and_no_arrow(cell, planes):
    """Found looking at p1_offsets.png: the legend covered the "operator's side" label."""
    from app.evaluation.report import p1_offsets_figure

    hands = {h: protocols.p1(cell, h, PointingError.paper(h), np.random.default_rng(1), planes, quiet, samples=5)
             for h in ("right", "left")}  # fmt: skip
    fig = p1_offsets_figure(hands)
    fig.canvas.draw()
    ax = fig.axes[0]
    box = ax.get_legend().get_window_extent()
    covered = [t.get_text() for t in ax.texts if t.get_text() and t.get_window_extent().overlaps(box)]
    assert covered == [], covered
    assert not ax.get_window_extent().overlaps(box)  # below the board's axes: no arrow under it either


def test_surrogate_and_fit(cell):
    exact = surrogate(cell, "right", PointingError.exact(), np.random.default_rng(0), n=10)
    assert exact["p1_mean_cm"] < 0.01 and exact["p3"]["5"] == 1.0 and exact["p2_large"] == 1.0
    error, figures = fit(cell, "right", candidates=10, seed=0)
    assert figures["loss"] == pytest.approx(loss(figures, "right", error))
    assert error.noise_m > 0 and 0 <= error.gesture_sd_m <= 0.05


def test_evaluate_command_prints_the_figures_and_writes_the_report(tmp_path):
    import json
    import subprocess
    import sys

    from .conftest import ROOT

    result = subprocess.run(
        [sys.executable, "-m", "app", "evaluate", "p1", "--hand", "left", "--out", str(tmp_path), "--json"],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    assert set(figures["p1"]["left"]) >= {"mean_cm", "std_cm"} and figures["p1"]["left"]["mean_cm"] > 1.0
    assert "evaluation done" in result.stderr
    report = (tmp_path / "report.md").read_text()
    assert "6.4-6.7" in report and (tmp_path / "p1_offsets.png").stat().st_size > 1000


def test_evaluate_prints_each_protocols_figures_as_it_ends_and_the_acceptance_table(tmp_path):
    import re

    result = _evaluate("p1", "--hand", "left", "--out", str(tmp_path), timeout=300)
    assert result.returncode == 0, result.stderr
    line = next(x for x in result.stderr.splitlines() if "P1 left" in x)
    mean = float(re.search(r"mean error ([0-9.]+) cm", line).group(1))
    assert mean > 1.0  # the left hand's error without a calibration (the paper: 6.4-6.7 cm)
    out = result.stdout.splitlines()
    head = next(i for i, x in enumerate(out) if x.startswith("Against the paper: "))
    met = int(re.match(r"Against the paper: (\d) of 1 figures", out[head]).group(1))
    row = next(x.split() for x in out[head:] if x.strip().startswith("P1 mean error"))
    assert row[-3:] == ["6.4-6.7", f"{mean:.2f}", "yes" if met else "NO"]
    assert f"| P1 mean error (cm) | left | 6.4-6.7 | {mean:.2f} |" in (tmp_path / "report.md").read_text()


def test_each_protocols_headline_gives_its_figures():
    from app.evaluation.report import headline

    assert headline("p1", {"mean_cm": 3.14159, "std_cm": 1.0}) == "mean error 3.14 cm (sd 1.00)"
    assert headline("p2", {"small_spacing_rates": {"B1": 0.6, "B2": 0.875}}) == "small spacing: B1 60%, B2 88%"
    assert headline("p3", {"rates": {"20": 1.0, "5": 0.25}}) == "areas 20 cm 100%, 5 cm 25%"
    line = headline("p4", {"pick": 0.8, "place_and_give": 0.85, "wrong_rate": 0.0, "questions_per_selection": 0.5})
    assert line == "pick 80%, place and give 85%; wrong 0.0%, 0.50 questions per selection"


def test_wilson_interval_contains_the_rate_and_narrows_with_trials():
    lo, hi = wilson(12, 16)
    assert lo < 0.75 < hi and hi - lo > 0.3
    lo2, hi2 = wilson(120, 160)
    assert lo < lo2 < 0.75 < hi2 < hi
    assert wilson(0, 10)[0] == 0.0 and wilson(10, 10)[1] == 1.0
    with pytest.raises(ValueError, match="trials"):
        wilson(0, 0)


def test_verdicts_judge_each_figure_as_the_acceptance_reads():
    results = {
        "p1": {"right": {"mean_cm": 3.1}, "left": {"mean_cm": 6.0}},
        "p3": {"right": {"rates": {"20": 1.0, "10": 0.60, "5": 0.25}}},
        "p4": {"left": {"pick": 0.8, "place_and_give": 0.85,
                        "counts": {"pick": [26, 32], "place_and_give": [17, 20]}}},
    }  # fmt: skip
    met = {(f, h): ok for f, h, _, _, ok in verdicts(results)}
    assert met[("P1 mean error (cm)", "right")] and not met[("P1 mean error (cm)", "left")]
    assert met[("P3 20 cm areas", "right")] and not met[("P3 10 cm areas", "right")]  # 60 vs 73: 13 points
    assert met[("P3 5 cm areas", "right")]
    assert met[("P4 place and give", "left")]  # inside the range
    assert met[("P4 pick", "left")]  # 81 %, but 26/32's interval reaches the paper's 69 %
    results["p4"]["left"]["counts"]["pick"] = [320, 400]  # the same rate, known far better
    assert not {(f, h): ok for f, h, _, _, ok in verdicts(results)}[("P4 pick", "left")]


def test_combine_adds_figures_leaf_by_leaf():
    a = {"p1_mean_cm": 3.0, "p3": {"10": 0.5}}
    b = {"p1_mean_cm": 0.5, "p3": {"10": 0.25}}
    assert combine(a, b) == {"p1_mean_cm": 3.5, "p3": {"10": 0.75}}
    assert combine(a, b, -1.0) == {"p1_mean_cm": 2.5, "p3": {"10": 0.25}}


# -- beyond the paper: features, what was meant, what was selected --------------------------------
def test_the_features_switch_on_exactly_what_they_name(cell):
    from modalities.pointing_calibration import OperatorCalibration

    paper = protocols.featured(cell, frozenset())
    assert (paper.snap.rule, paper.gesture.activation, paper.calibration) == ("nearest", False, None)
    posterior = protocols.featured(cell, frozenset({"posterior"}))
    assert (posterior.snap.rule, posterior.gesture.activation) == ("posterior", False)
    cal = OperatorCalibration("ann", {})
    assert protocols.featured(cell, frozenset({"calibration"}), cal).calibration is cal
    assert protocols.featured(cell, frozenset({"activation"}), cal).calibration is None  # not asked for
    with pytest.raises(ValueError, match="needs the operator's calibration"):
        protocols.featured(cell, frozenset({"calibration"}))
    with pytest.raises(ValueError, match="unknown features"):
        protocols.featured(cell, frozenset({"telepathy"}))


def test_selections_are_judged_right_wrong_or_none_with_their_questions():
    S = protocols.Selection
    j = protocols.judged([S("a", "a", latency_s=0.2), S("a", "b"), S("a", None, questions=2), S("b", "b", questions=1)])
    assert (j["right_rate"], j["wrong_rate"], j["questions_per_selection"]) == (0.5, 0.25, 0.75)
    assert j["selection_latency_s"] == {"median": 0.2, "n": 1}  # only a selection made without a question


def test_a_task_is_wrong_when_the_robot_took_another_target_than_the_script_meant(cell):
    from app.sim.cell import Point, Say

    script = [Say(0.0, "pick"), Point(0.5, "bb1", 2.0), Say(5.0, "place"), Point(5.5, "left_area", 2.0),
              Say(10.0, "give me the screwdriver"), Say(20.0, "place it in the right area")]  # fmt: skip
    skills = [{"t": 1.0, "skill": "pick", "target": "bb2", "area": None, "ok": True},
              {"t": 6.0, "skill": "place", "target": "bb2", "area": "left_area", "ok": True},
              {"t": 11.0, "skill": "give", "target": "sd1", "area": None, "ok": True},
              {"t": 21.0, "skill": "place", "target": "bb1", "area": "left_area", "ok": True},
              {"t": 22.0, "skill": "place", "target": "bb1", "area": None, "ok": True}]  # fmt: skip  # a put-down
    wrong = protocols.wrong_targets(script, skills, cell)
    assert [(w["t"], w["meant"]) for w in wrong] == [(1.0, "bb1"), (21.0, "right_area")]


def test_an_unsure_selection_is_a_question_the_operator_answers_and_a_clear_one_is_fast(cell, planes):
    used = protocols.featured(cell, frozenset({"posterior", "activation"}))
    r2 = protocols.p2(used, "right", PointingError.exact(), np.random.default_rng(2), planes["aruco"], quiet,
                      selections=1)  # fmt: skip
    at4, at40 = r2["judged_by_side_cm"]["4"], r2["judged_by_side_cm"]["40"]
    assert at40["questions_per_selection"] == 0 and at40["right_rate"] == 1.0
    assert at40["selection_latency_s"]["median"] < 0.3  # the paper's 15 samples take 0.5 s
    assert at4["wrong_rate"] == 0 and at4["right_rate"] == 1.0  # uncalibrated: asked, answered
    assert at4["questions_per_selection"] >= 0.5
    s = summary({"seed": 2, "hands": ["right"], "features": ["posterior", "activation"], "p2": {"right": r2}})
    assert set(summary({"seed": 2, "hands": ["right"], "p2": {"right": r2}})["p2"]["right"]) == {
        "small_spacing",
        "by_side_cm",
    }  # no feature: the reproduction's layout, as it was
    assert set(s["p2"]["right"]) >= {"wrong_rate", "questions_per_selection", "selection_latency_s"}
    assert s["selection_latency_s"]["right"]["median"] < 0.3


def _evaluate(*args, timeout=600):
    import subprocess
    import sys

    from .conftest import ROOT

    return subprocess.run([sys.executable, "-m", "app", "evaluate", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip


@pytest.mark.parametrize(
    ("args", "said"),
    [(["--features", "calibration,magic"], "expected none, all or a comma-separated list"),
     (["--features", ""], "expected none, all or a comma-separated list"),
     (["--compare", "--features", "all"], "--compare runs without features")],
)  # fmt: skip
def test_a_wrong_features_option_is_one_line_and_exit_2(tmp_path, args, said):
    result = _evaluate("p1", "--out", str(tmp_path), *args, timeout=120)
    assert result.returncode == 2 and said in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr


def test_evaluate_with_calibration_calibrates_first_and_keeps_the_json_layout(tmp_path):
    import json

    result = _evaluate("p1", "--hand", "left", "--features", "calibration", "--out", str(tmp_path), "--json")
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    left = figures["p1"]["left"]
    assert set(left) >= {"mean_cm", "std_cm", "clicked_mean_cm", "workplane_mean_cm", "wrong_rate",
                         "questions_per_selection"}  # fmt: skip
    assert left["mean_cm"] < 2.5  # the paper: 6.4-6.7 cm for the left hand
    assert "calibration" in (tmp_path / "report.md").read_text()


def test_a_fitted_pointing_model_is_written_and_taken_by_evaluate_demo_and_scenarios(tmp_path):
    import json

    from app.sim.operator import PAPER_FIT, load_pointing
    from app.sim.scenario import load_scenario

    from .conftest import ROOT

    model = tmp_path / "pointing.yaml"
    result = _evaluate("fit", "--hand", "right", "--candidates", "5", "--corrections", "0", "--save", str(model),
                       "--json", timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr
    fitted = json.loads(result.stdout)["right"]["error"]
    models = load_pointing(model)
    assert models["dominant"].bias_m == pytest.approx(fitted["bias_m"], abs=1e-5)
    assert models["other"] == PAPER_FIT["other"]  # not fitted: the paper model, said in the file
    assert "the rest: the paper fit" in model.read_text()
    scenario = tmp_path / "s.yaml"
    text = (ROOT / "tests/scenarios/contract_example.yaml").read_text()
    scenario.write_text(text.replace("pointing: {bias_m: 0.03, noise_m: 0.005}", "pointing: pointing.yaml", 1))
    assert load_scenario(scenario).pointing == models["dominant"]
    scenario.write_text(text.replace("pointing: {bias_m: 0.03, noise_m: 0.005}", "pointing: missing.yaml", 1))
    with pytest.raises(Exception, match=r"operator\.pointing"):
        load_scenario(scenario)
    p1 = _evaluate("p1", "--hand", "right", "--pointing", str(model), "--out", str(tmp_path / "ev"), "--json")
    assert p1.returncode == 0, p1.stderr
    assert f"| right | {models['dominant'].bias_m * 100:.1f} |" in (tmp_path / "ev" / "report.md").read_text()


@pytest.mark.slow
def test_p4_counts_the_robots_own_failures_by_the_reason_it_gave(cell, monkeypatch):
    from app.cli.evaluate import summary
    from app.evaluation import protocols
    from skills.robot import RobotFailure

    monkeypatch.setattr(protocols, "P4_GRASP_FAIL_RATE", 1.0)  # every grasp slips: the robot says so each time
    result = protocols.p4(cell, "right", lambda _: None, runs=1)
    failed = result["robot_failures"]
    assert set(failed) <= {f.value for f in RobotFailure} and all(n > 0 for n in failed.values())
    assert failed.get(RobotFailure.GRASP_FAILED.value, 0) >= 3, failed  # T1's two picks and T2's at least
    assert result["pick"] == 0.0, "a pick whose grasp failed is not a success"
    assert summary({"p4": {"right": result}})["p4"]["right"]["robot_failures"] == failed
