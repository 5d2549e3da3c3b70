"""Every scenario of tests/scenarios, and the evaluation's own protocol files (P4's T1-T3),
passes; the runner keeps the scenario contract (tests/scenarios/README.md)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from app.sim.scenario import load_scenario, run
from modalities.schema import ConfigError

from .conftest import ROOT

PROTOCOLS = ROOT / "app" / "evaluation" / "protocols"
SCENARIOS = sorted([*(ROOT / "tests" / "scenarios").glob("*.yaml"), *PROTOCOLS.glob("*.yaml")])


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS, ids=[f"{p.parent.name}/{p.stem}" for p in SCENARIOS])
def test_scenario_passes(path):
    result = run(load_scenario(path))
    failed = [e for e in result["expectations"] if not e["ok"]]
    assert result["passed"], f"{path.name}: {failed}\nsaid: {result['said']}\nskills: {result['skills']}"


def test_the_paper_scenarios_are_all_there():
    names = {p.stem for p in SCENARIOS if p.parent.name == "scenarios"}
    protocols = {p.stem for p in PROTOCOLS.glob("*.yaml")}
    for flow in ("t1_sort", "t2_group", "t3_give"):
        assert {f"{flow}_right", f"{flow}_left"} <= names & protocols


@pytest.mark.slow
def test_report_holds_the_contract_keys_and_is_deterministic():
    scenario = load_scenario(ROOT / "tests/scenarios/t1_sort_right.yaml")
    a, b = run(scenario), run(scenario)
    assert a == b
    assert {"passed", "events", "skills", "said", "final", "expectations"} <= set(a)
    assert {e["kind"] for e in a["events"]} >= {"heard", "said", "snap", "skill"}
    assert all({"t", "kind"} <= set(e) for e in a["events"])
    assert all({"t", "skill", "target", "area", "ok"} <= set(s) for s in a["skills"])
    assert set(a["final"]) >= {"holding", "objects"}
    assert all({"at", "area"} <= set(o) for o in a["final"]["objects"].values())
    assert all({"ok", "detail"} <= set(e) for e in a["expectations"])
    json.dumps(a)  # serialisable


def test_a_physics_client_given_back_by_one_session_runs_the_next_as_a_new_one_would():
    """A scenario's physics client is emptied and reused by the next session (connecting
    costs 16 ms a session): a run on a client that another scenario's world has used reports
    exactly what a run on a new client reports."""
    from app.sim import panda

    grasp, sort = (load_scenario(ROOT / f"tests/scenarios/{n}.yaml") for n in ("grasp_fails", "t1_sort_right"))
    with panda._IDLE_LOCK:
        panda._IDLE.clear()  # the first run connects a client of its own
    first = run(grasp)
    assert len(panda._IDLE) == 1  # given back
    run(sort)  # on that client
    assert run(grasp) == first  # and again, after sort's world


def app(*args):
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_exit_1_when_an_expectation_does_not_hold(tmp_path):
    doc = yaml.safe_load((ROOT / "tests/scenarios/stop_before_pick.yaml").read_text())  # bb1 there, never picked
    doc["expect"].append({"skill": "pick", "target": "bb1"})
    path = tmp_path / "wrong.yaml"
    path.write_text(yaml.safe_dump(doc))
    result = app("scenario", str(path), "--json")
    assert result.returncode == 1
    report = json.loads(result.stdout)
    assert report["passed"] is False
    assert [e["ok"] for e in report["expectations"]][-1] is False
    assert "no later skill matches" in report["expectations"][-1]["detail"]


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (lambda d: d["operator"].update(hand="both"), "operator.hand"),
        (lambda d: d["script"].append({"at": 1.0, "point": "bb9", "for": 1.0}), "script[2].point"),
        (lambda d: d["script"].append({"at": 1.0, "wave": True}), "script[2].say"),
        (lambda d: d.update(until="later"), "until"),
        (lambda d: d["expect"].append({"object": "nope", "in_area": None}), "expect[3].object"),
        (lambda d: d.update(cell="config/missing.yaml"), "cell"),
        (lambda d: d["operator"].update(pointing="wild"), "operator.pointing"),
        (
            lambda d: d.setdefault("world", {}).update(
                areas=[{"id": "stop", "center": [0.4, 0.3], "size": [0.1, 0.1]}]
            ),
            "world.areas.stop.names",
        ),  # a spoken name of the stop command
        (
            lambda d: d.setdefault("world", {}).update(
                areas=[{"id": "edge", "center": [0.78, 0.3], "size": [0.1, 0.1]}]
            ),
            "world.areas[0].center",
        ),  # the centre is on the board, half of the area is not
        (
            lambda d: d.setdefault("world", {}).update(
                areas=[
                    {"id": "a", "center": [0.3, 0.3], "size": [0.1, 0.1]},
                    {"id": "a", "center": [0.5, 0.3], "size": [0.1, 0.1]},
                ]
            ),
            "world.areas[1].id",
        ),
        (
            lambda d: d.update(bystanders=[{"position": [0.8, 0.9], "script": [{"at": 1.0, "say": "pick"}]}]),
            "bystanders[0].script[0].say",
        ),  # bystanders do not speak to the cell
        (lambda d: d["expect"].append({"skill": "pick", "target": "bb9"}), "expect[3].target"),  # never there
        (lambda d: d["expect"].append({"holding": "bb9"}), "expect[3].holding"),
        (lambda d: d.update(faults={"grasp_fails": ["bb9"]}), "faults.grasp_fails"),
        (lambda d: d["script"].append({"at": 99.0, "say": "pick"}), "script[2].at"),  # after until: never said
        (lambda d: d.update(until=1e8), "until"),
        (lambda d: d["operator"].update(pointing={"noise_m": 1e300}), "operator.pointing.noise_m"),
        (lambda d: d["operator"].update(pointing={"bias_m": -3.0}), "operator.pointing.bias_m"),
        (lambda d: d["script"].append({"at": 1.0, "point": [1e308, -1e308], "for": 1.0}), "script[2].point"),
        (lambda d: d["script"].append({"at": 1.0, "point": [0.3, 0.3], "for": 1e300}), "script[2].for"),
        (lambda d: d.update(bystanders=[{"position": [50, 50], "script": []}]), "bystanders[0].position"),
        (
            lambda d: d.setdefault("world", {}).update(
                areas=[
                    {"id": "a", "center": [0.3, 0.3], "size": [0.1, 0.1]},
                    {"id": "b", "center": [0.35, 0.3], "size": [0.1, 0.1]},
                ]
            ),
            "world.areas[1]",
        ),  # overlapping areas
    ],
)
def test_invalid_files_exit_2_naming_the_file_and_key(tmp_path, edit, key, capsys):
    doc = yaml.safe_load((ROOT / "tests/scenarios/no_detections.yaml").read_text())
    edit(doc)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    assert err.value.key == key and str(path) in str(err.value)
    from app import cli  # the command in process: what a subprocess would add is tested once, below

    assert cli.main(["scenario", str(path)]) == 2
    stderr = capsys.readouterr().err
    assert str(path) in stderr and key in stderr


@pytest.mark.parametrize(
    ("typo", "meant"),
    [("untill", "until"), ("wrold", "world"), ("scirpt", "script"), ("operater", "operator")],
)
def test_a_mistyped_key_is_named_first_with_what_was_meant(tmp_path, typo, meant):
    """Not "key 'until' missing" at 2:1, nor a later consequence of the key's absence."""
    doc = yaml.safe_load((ROOT / "tests/scenarios/close_bolts_asks_which.yaml").read_text())
    doc[typo] = doc.pop(meant)
    path = tmp_path / "typo.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    assert err.value.key == typo and f"did you mean '{meant}'" in str(err.value)


def test_a_missing_key_of_a_nested_section_is_reported_as_its_typo(tmp_path):
    doc = yaml.safe_load((ROOT / "tests/scenarios/close_bolts_asks_which.yaml").read_text())
    doc["operator"]["hnad"] = doc["operator"].pop("hand")
    path = tmp_path / "typo.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    assert err.value.key == "operator.hnad" and "did you mean 'hand'" in str(err.value)


def test_snapshots_show_the_tree_at_each_decision():
    result = app("scenario", str(ROOT / "tests/scenarios/give_by_speech.yaml"), "--snapshots")
    assert result.returncode == 0, result.stderr
    assert result.stdout.count("--- t =") >= 2  # the selection, then the hand-over's end
    assert "Give flow" in result.stdout and "✓" in result.stdout  # unicode statuses
    assert "give failed [-]" in result.stdout and "Say why" not in result.stdout  # only what ran is expanded


def test_paper_pointing_still_selects_well_separated_objects(tmp_path):
    doc = yaml.safe_load((ROOT / "tests/scenarios/point_off_table_first.yaml").read_text())
    doc["operator"]["pointing"] = "paper"
    path = Path(tmp_path / "paper.yaml")
    path.write_text(yaml.safe_dump(doc))
    assert run(load_scenario(path))["passed"]
