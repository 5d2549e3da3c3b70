"""`python -m app scenario FILE [--json] [--snapshots]`: a scripted session on simulated time.

The file follows the scenario contract (tests/scenarios/README.md) (name, seed, cell, operator, world, script, until,
expect). Beyond it: a skill expectation may say ``succeeded: false`` (default true), and two
optional top-level keys: ``detection`` (the simulated detector's error rates:
``noise_m``, ``miss_rate``, ``ghost_rate``, ``misclass_rate``) and ``faults``
(``grasp_fails``: object ids whose grasp fails). Exit status: 0 when every expectation
holds, 1 when one does not, 2 when the file is invalid (the message names the file and key).
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Collection
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import py_trees

from app.cell import CellConfig, WorldObject, read_object
from app.runtime.decision import snapshot, watch
from app.runtime.recording import SessionRecorder
from app.sim.cell import Point, Say, SimulatedOperator
from app.sim.detector import DetectorErrors
from app.sim.operator import PointingError, pointing_for
from app.sim.robot import Faults
from app.sim.session import SimulatedSession, simulated_session
from modalities.cell import PlaceArea, check_area, check_areas_apart, check_operator_near_board, check_spoken_names
from modalities.pointing_calibration import read_calibration
from modalities.schema import Section, load_yaml
from skills.speaker import Voice

ROOT = Path(__file__).resolve().parents[2]
SKILLS = ("pick", "place", "give")
MAX_UNTIL_S = 3600.0  # an hour of simulated time: longer is a typo, not a session
MAX_POINTING_ERROR_M = 0.5  # a pointing error model's bias or noise: more points at another table
MAX_OFF_BOARD_M = 1.0  # a spot pointed at [x, y] lies on the board or at most this far beside it


@dataclass(frozen=True)
class Scenario:
    source: str
    name: str
    seed: int
    cell: CellConfig
    hand: str
    pointing: PointingError
    script: list[Say | Point]
    until: float
    expect: list[dict[str, Any]]
    detector: DetectorErrors
    faults: Faults
    bystanders: tuple[Bystander, ...] = ()
    answers: bool = True  # the operator answers the cell's "which one?" questions


@dataclass(frozen=True)
class Bystander:
    """Another person in the camera's view (an extension of the contract's ``bystanders``):
    where they stand (workplane x, y), the hand they point with, and when they point."""

    position: tuple[float, float]
    hand: str
    script: tuple[Point, ...]


SCENARIO_KEYS = ("name", "seed", "cell", "operator", "world", "script", "bystanders", "until", "expect", "detection",
                 "faults")  # fmt: skip


def load_scenario(path: str | Path, text: str | None = None,
                  cell_file: tuple[str | Path, str | None] | None = None) -> Scenario:  # fmt: skip
    """Read and validate a scenario file (``text``: its text, already read; ``cell_file``: the
    cell file's path and its text (None: read it), instead of the file's ``cell`` key: a replay).

    Raises:
        ConfigError: naming the file and the key.
    """
    top = load_yaml(path, text)
    top.known(*SCENARIO_KEYS)  # "untill", "wrold": named first, not a later consequence
    name = top.text("name", Path(path).stem)
    seed = top.integer("seed", 0, min=0)
    cell_key = top.text("cell", str(ROOT / "config" / "cell.yaml"))
    cell_path, cell_text = cell_file if cell_file is not None else (_resolve(top, cell_key, Path(path)), None)
    cell = CellConfig.load(cell_path, cell_text)
    op = top.section("operator")
    hand = op.text("hand", choices=("right", "left"))
    pointing = _pointing(op, hand, cell.operator.handedness)
    answers = op.boolean("answers", True)
    calibration = read_calibration(op)  # the operator's pointing calibration, applied as in a live cell
    if calibration is not None:
        cell = dataclasses.replace(cell, calibration=calibration)
    op.done()
    cell = _world(top, cell)
    script = _script(top, cell)
    until = top.number("until", min=0.0, exclusive_min=True, max=MAX_UNTIL_S)
    late = [i for i, action in enumerate(script) if action.at >= until]
    if late:
        raise top.error(f"script[{late[0]}].at", f"a time before until ({until} s)", script[late[0]].at)
    expect = _expectations(top, cell)
    detector = _detector(top.section("detection", {}))
    faults = _faults(top.section("faults", {}), {o.id for o in cell.objects})
    bystanders = tuple(_bystander(b, cell) for b in top.sections("bystanders", []))
    top.done()
    return Scenario(top.source, name, seed, cell, hand, pointing, script, until, expect, detector, faults, bystanders,
                    answers)  # fmt: skip


def _resolve(top: Section, value: str, scenario_path: Path) -> Path:
    candidate = Path(value)
    for base in (Path.cwd(), scenario_path.parent, ROOT):
        if (base / candidate).is_file():
            return base / candidate
    raise top.error("cell", "a cell file (relative to the working folder, the scenario or the project)", value)


def _pointing(op: Section, hand: str, dominant: str) -> PointingError:
    raw = op.raw("pointing", "exact")
    if raw == "exact":
        return PointingError.exact()
    if raw == "paper":
        return PointingError.paper(hand, dominant)
    if isinstance(raw, str) and raw.endswith((".yaml", ".yml")):  # a pointing file (evaluate fit --save FILE)
        path = Path(raw) if Path(raw).is_absolute() else Path(op.source).parent / raw
        if not path.is_file():
            raise op.error("pointing", "a pointing file that exists (python -m app evaluate fit --save FILE)", raw)
        return pointing_for(str(path), hand, dominant)
    if isinstance(raw, dict):
        p = op.section("pointing")
        error = PointingError(bias_m=p.number("bias_m", 0.0, min=-MAX_POINTING_ERROR_M, max=MAX_POINTING_ERROR_M),
                              noise_m=p.number("noise_m", 0.0, min=0.0, max=MAX_POINTING_ERROR_M))  # fmt: skip
        # bias_m: a constant overshoot along the pointing direction; noise_m: per frame
        p.done()
        return error
    raise op.error("pointing", "exact, paper, a pointing file (.yaml) or {bias_m: metres, noise_m: metres}", raw)


def _world(top: Section, cell: CellConfig) -> CellConfig:
    if "world" not in top:
        return cell
    w = top.section("world")
    objects, areas = cell.objects, dict(cell.areas)
    if "objects" in w:
        objects = tuple(_object(s, cell) for s in w.sections("objects"))
        ids = [o.id for o in objects]
        if len(set(ids)) != len(ids):
            raise w.error("objects", "objects with different ids", ids)
    if "areas" in w:
        areas = {}
        for s in w.sections("areas"):
            aid = s.text("id")
            if aid in areas:
                raise s.error("id", "an area id not used before in world.areas", aid)
            names = cell.areas[aid].names if aid in cell.areas else (aid.replace("_", " "),)
            center, size = s.numbers("center", 2), s.numbers("size", 2)
            areas[aid] = PlaceArea(aid, names, (center[0], center[1]), (size[0], size[1]))
            check_area(s, areas[aid], cell.board)
            s.done()
        check_areas_apart(w, "areas", list(areas.values()))
        check_spoken_names(top, cell.classes, cell.groups, areas, cell.vocabulary, areas_key="world.areas")
    w.done()
    return dataclasses.replace(cell, objects=objects, areas=MappingProxyType(areas))


def _object(s: Section, cell: CellConfig) -> WorldObject:
    return read_object(s, cell.classes, cell.board.size)


def _script(top: Section, cell: CellConfig) -> list[Say | Point]:
    script: list[Say | Point] = []
    for s in top.sections("script"):
        at = s.number("at", min=0.0)
        if "say" in s:
            script.append(Say(at, s.text("say")))
        elif "point" in s:
            script.append(_point(s, at, cell))
        else:
            raise s.error("say", "an action: say: TEXT, or point: TARGET with for: SECONDS")
        s.done()
    return script


def _point(s: Section, at: float, cell: CellConfig) -> Point:
    known = {o.id for o in cell.objects} | set(cell.areas)
    raw = s.raw("point")
    if isinstance(raw, str):
        if raw not in known:
            raise s.error("point", f"an object id, an area id ({', '.join(sorted(known))}) or [x, y]", raw)
        target: str | tuple[float, float] = raw
    else:
        xy = s.numbers("point", 2)
        target = (xy[0], xy[1])
        w, h = cell.board.size
        m = MAX_OFF_BOARD_M
        if not (-m <= xy[0] <= w + m and -m <= xy[1] <= h + m):
            raise s.error("point", f"[x, y] within {m} m of the {w} x {h} m board (or an id)", list(xy))
    duration = s.number("for", min=0.0, exclusive_min=True, max=MAX_UNTIL_S)
    meant = _known(s, "meant", known, "an object id or an area id", None) if "meant" in s else None
    return Point(at, target, duration, meant)


def _bystander(b: Section, cell: CellConfig) -> Bystander:
    position = b.numbers("position", 2)
    check_operator_near_board(b, dataclasses.replace(cell.operator, position=(position[0], position[1])), cell.board)
    hand = b.text("hand", "right", choices=("right", "left"))
    script = []
    for s in b.sections("script", []):
        if "say" in s:
            raise s.error("say", "{at, point, for} only: bystanders do not speak to the cell")
        script.append(_point(s, s.number("at", min=0.0), cell))
        s.done()
    b.done()
    return Bystander((position[0], position[1]), hand, tuple(script))


def _known(s: Section, key: str, ids: Collection[str], what: str, default: Any = ...) -> str | None:
    """An id of ``ids`` under ``key`` (null allowed when a default is given): an expectation
    naming what is not there could never hold, so the file is wrong, not the run."""
    value = s.raw(key) if default is ... else s.raw(key, default)
    if value is None and default is not ...:
        return None
    if not isinstance(value, str) or value not in ids:
        raise s.error(key, f"{what} ({', '.join(sorted(ids))}){'' if default is ... else ' or null'}", value)
    return value


def _expectations(top: Section, cell: CellConfig) -> list[dict[str, Any]]:
    out = []
    objects, areas = {o.id for o in cell.objects}, set(cell.areas)
    for s in top.sections("expect"):
        if "skill" in s:
            e = {
                "skill": s.text("skill", choices=SKILLS),
                "target": _known(s, "target", objects, "an object id", None),
                "area": _known(s, "area", areas, "an area id", None),
                "succeeded": s.boolean("succeeded", True),
            }
        elif "no_skill" in s:
            e = {"no_skill": s.text("no_skill", choices=SKILLS)}
        elif "said" in s:
            e = {"said": s.text("said")}
        elif "holding" in s:
            e = {"holding": _known(s, "holding", objects, "an object id", None)}
        elif "object" in s:
            oid = _known(s, "object", objects, "an object of the world")
            e = {"object": oid, "in_area": _known(s, "in_area", areas, "an area id", None)}
        else:
            raise s.error("skill", "an expectation: skill, no_skill, said, holding or object")
        s.done()
        out.append(e)
    return out


def _detector(s: Section) -> DetectorErrors:
    d = DetectorErrors(
        s.number("noise_m", 0.0, min=0.0),
        s.number("miss_rate", 0.0, min=0.0, max=1.0),
        s.number("ghost_rate", 0.0, min=0.0, max=1.0),
        s.number("misclass_rate", 0.0, min=0.0, max=1.0),
    )
    s.done()
    return d


def _faults(s: Section, objects: Collection[str]) -> Faults:
    fails = set(s.texts("grasp_fails", []))
    unknown = sorted(fails - set(objects))
    if unknown:
        raise s.error("grasp_fails", f"object ids of the world ({', '.join(sorted(objects))})", unknown[0])
    faults = Faults(grasp_fails=fails)
    s.done()
    return faults


# -- running and judging ------------------------------------------------------------------------
def people_for(scenario: Scenario) -> tuple[SimulatedOperator, list[SimulatedOperator]]:
    """The scenario's operator and bystanders (who point exactly where they point)."""
    rng = np.random.default_rng(scenario.seed)
    operator = SimulatedOperator(scenario.cell, scenario.hand, scenario.pointing, scenario.script, rng,
                                 answers=scenario.answers)  # fmt: skip
    bystanders = [
        SimulatedOperator(scenario.cell, b.hand, PointingError.exact(), list(b.script), rng, position=b.position)
        for b in scenario.bystanders
    ]
    return operator, bystanders


def session_for(scenario: Scenario, voice: Voice | None = None, keep_events: int | None = None,
                recorder: SessionRecorder | None = None) -> SimulatedSession:  # fmt: skip
    """The simulated session a scenario runs in: its people, detector and faults (and every
    event kept, unless ``keep_events`` says how many), recorded by ``recorder``."""
    operator, bystanders = people_for(scenario)
    return simulated_session(scenario.cell, operator, bystanders=bystanders, detector_errors=scenario.detector,
                             faults=scenario.faults, seed=scenario.seed, voice=voice,
                             keep_events=keep_events, recorder=recorder)  # fmt: skip


def recorder_for(scenario: Scenario, path: str | Path) -> SessionRecorder:
    """A recording of ``scenario``'s session into ``path``, with its scenario and cell files."""
    session = {"kind": "scenario", "name": scenario.name, "scenario": scenario.source, "cell": scenario.cell.source}
    files = {"scenario.yaml": Path(scenario.source), "cell.yaml": Path(scenario.cell.source)}
    return SessionRecorder(path, session, files)


def run(scenario: Scenario, snapshots: bool = False, out: Any = None, recorder: SessionRecorder | None = None,
        prepare: Callable[[SimulatedSession], None] | None = None) -> dict[str, Any]:  # fmt: skip
    """Runs ``scenario`` and reports on it, recorded by ``recorder`` (closed at the end);
    ``prepare`` sees the session before it starts (a viewer)."""
    session = session_for(scenario, recorder=recorder)
    if prepare is not None:
        prepare(session)
    if snapshots:
        watch(session.tree, _snapshot_printer(session, out or sys.stdout))
    try:
        session.run_until(scenario.until)
        return report(scenario, session)
    finally:
        if recorder is not None:
            recorder.close()
        session.close()


def _snapshot_printer(session: SimulatedSession, out: Any) -> Any:
    """A post-tick handler: at each tick with a decision, snap or skill event, those events
    and the tree's snapshot (what ran this tick)."""
    seen = {"n": 0}

    def after_tick(tree: py_trees.trees.BehaviourTree) -> None:
        decisive = [e for e in session.events.events if e.kind in ("decision", "snap", "skill")]
        if len(decisive) != seen["n"]:
            new, seen["n"] = decisive[seen["n"] :], len(decisive)
            print(f"--- t = {session.clock():.2f} s", file=out)
            for e in new:
                print(f"    {e.kind}: { ({k: v for k, v in e.fields.items()}) }", file=out)
            print(snapshot(tree, session.clock()).text, file=out)

    return after_tick


def report(scenario: Scenario, session: SimulatedSession) -> dict[str, Any]:
    world = session.sim.world
    skills = [
        {"t": round(float(h["t"]), 4), "skill": h["skill"], "target": h["target"], "area": h["area"], "ok": h["ok"],
         **({"reason": h["reason"]} if h["ok"] is False else {}),  # why it failed, as the robot said it
         **({"knocked": h["knocked"]} if h.get("knocked") else {})}  # objects it moved that it did not take
        for h in session.sim.robot.history
    ]  # fmt: skip
    said = [e.fields["text"] for e in session.events.of("said")]
    final = {
        "holding": world.held,
        "objects": {
            o.id: {"at": [round(o.xy[0], 4), round(o.xy[1], 4)], "area": world.area_of(o.id), "state": o.state}
            for o in world.objects.values()
        },
    }
    expectations = _judge(scenario.expect, skills, said, final)
    return {
        "name": scenario.name,
        "passed": all(e["ok"] for e in expectations),
        "events": [e.as_dict() for e in session.events.events],
        "skills": skills,
        "said": said,
        "final": final,
        "expectations": expectations,
    }


Record = dict[str, Any]


def _judge(expect: list[Record], skills: list[Record], said: list[str], final: Record) -> list[Record]:
    results = []
    cursor = 0  # skill entries match in order
    for e in expect:
        if "skill" in e:
            want = {("ok" if k == "succeeded" else k): v for k, v in e.items() if v is not None}
            found = next(
                (i for i in range(cursor, len(skills)) if all(skills[i].get(k) == v for k, v in want.items())), None
            )
            ok = found is not None
            if ok:
                assert found is not None
                cursor = found + 1
            detail = f"matched skill #{found}" if ok else f"no later skill matches {want}; skills: {_brief(skills)}"
        elif "no_skill" in e:
            started = [s for s in skills if s["skill"] == e["no_skill"]]
            ok = not started
            detail = "none started" if ok else f"{len(started)} started: {_brief(started)}"
        elif "said" in e:
            hits = [line for line in said if e["said"].lower() in line.lower()]
            ok = bool(hits)
            detail = f"said: {hits[0]!r}" if ok else f"never said; said: {said}"
        elif "holding" in e:
            ok = final["holding"] == e["holding"]
            detail = f"holding {final['holding']!r}"
        else:
            obj = final["objects"][e["object"]]
            ok = obj["area"] == e["in_area"]
            detail = f"{e['object']} is {obj['state']} at {obj['at']}, area {obj['area']!r}"
        results.append({**e, "ok": ok, "detail": detail})
    return results


def _brief(skills: list[dict[str, Any]]) -> str:
    def one(s: Record) -> str:
        area = f", {s['area']}" if s["area"] else ""
        return f"{s['skill']}({s['target']}{area}){'' if s['ok'] else ' failed'}"

    return ", ".join(one(s) for s in skills) or "none"
