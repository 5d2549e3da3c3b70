"""The protocols P1-P4 of the paper, run on the simulated cell with the real refinery,
strategies and tree. Each returns plain figures (dicts) that the report and ``--json`` use.

Features beyond the paper (``FEATURES``) are switched on in the cell the protocols run on
(:func:`featured`); with none, the cell is the paper's system. Every selection is judged
against what the operator meant: right, wrong (another target: the robot would move to it),
or none; a question ("The left or the right bolt?") is answered by the simulated operator,
who knows what they meant, and counted.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.evaluation.layouts import P1_TARGETS, P2_SIDES_CM, P3_SIDES_CM, p2_bolts, p3_tiles
from app.evaluation.pointer import Pointer
from app.sim.camera import SimulatedCamera
from app.sim.detector import DetectorErrors
from app.sim.operator import PointingError
from app.sim.robot import Faults
from app.sim.scenario import load_scenario, run
from modalities.calibration import corners_from_pixels, corners_of_board
from modalities.detection import Detection
from modalities.pointing_calibration import OperatorCalibration
from modalities.refinery import GesturePoint
from modalities.workplane import Workplane
from skills.snap.factory import snap_context
from skills.snap.gesture import GestureToArea, GestureToObject
from skills.snap.goal import SnapGoal, SnapResult, TargetType
from skills.snap.inputs import SnapInputs
from trees.doubt import MAX_QUESTIONS

Progress = Callable[[str], None]
FEATURES = ("calibration", "activation", "posterior")


def featured(cell: CellConfig, features: frozenset[str], calibration: OperatorCalibration | None = None) -> CellConfig:
    """``cell`` with exactly ``features`` on: ``calibration`` (the operator's, given), gesture
    ``activation``, the ``posterior`` rule (off: the paper's nearest-object rule)."""
    unknown = set(features) - set(FEATURES)
    if unknown:
        raise ValueError(f"unknown features {sorted(unknown)}, expected some of {', '.join(FEATURES)}")
    if "calibration" in features and calibration is None:
        raise ValueError("the calibration feature needs the operator's calibration")
    return dataclasses.replace(
        cell,
        snap=dataclasses.replace(cell.snap, rule="posterior" if "posterior" in features else "nearest"),
        gesture=dataclasses.replace(cell.gesture, activation="activation" in features),
        calibration=calibration if "calibration" in features else None,
    )


@dataclass(frozen=True)
class Selection:
    """One selection judged: what was chosen (after any question), how many questions it
    took, and the time from the gesture's first point to a selection made without one."""

    meant: str
    chosen: str | None
    questions: int = 0
    latency_s: float | None = None

    @property
    def wrong(self) -> bool:
        return self.chosen is not None and self.chosen != self.meant


def judged(selections: list[Selection]) -> dict[str, Any]:
    """Right, wrong and question rates and the latency of clear selections."""
    n = len(selections)
    latencies = [s.latency_s for s in selections if s.latency_s is not None]
    return {
        "right_rate": round(sum(s.chosen == s.meant for s in selections) / n, 4) if n else None,
        "wrong_rate": round(sum(s.wrong for s in selections) / n, 4) if n else None,
        "questions_per_selection": round(sum(s.questions for s in selections) / n, 4) if n else None,
        "selection_latency_s": latency(latencies),
        "latencies_s": [round(v, 4) for v in latencies],
    }


def latency(values: list[float]) -> dict[str, Any]:
    return {"median": round(float(np.median(values)), 4) if values else None, "n": len(values)}


ROOT = Path(__file__).resolve().parent.parent.parent
PROTOCOLS = Path(__file__).resolve().parent / "protocols"  # the paper's T1-T3 as scenario files


def workplanes(cell: CellConfig, rng: np.random.Generator) -> dict[str, Workplane]:
    """The two workplane definitions of the paper, from the simulated camera's images: ArUco
    markers (with depth) and four clicked corners (a pixel's rounding off, on the depth)."""
    m = cell.camera
    camera = SimulatedCamera(m.intrinsics, m.camera_from_workplane, m.depth_scale_m)
    images = [camera.render_board(cell.board, blur_px=0.8, noise=3.0, rng=rng) for _ in range(3)]
    depth = camera.render_depth(noise_m=0.002, rng=rng)
    aruco = corners_of_board(cell.board, images, m.intrinsics, depths=[depth]).corners_camera
    truth_px = m.intrinsics.project(m.camera_from_workplane.apply(cell.board.corners_workplane))
    clicked_px = np.rint(truth_px + rng.uniform(-1.0, 1.0, truth_px.shape))  # a careful click
    clicked = corners_from_pixels(clicked_px, depth, m.intrinsics)
    return {
        "aruco": Workplane.from_corners(aruco, source="aruco_depth", camera_frame=m.frame),
        "clicked": Workplane.from_corners(clicked, source="corners", camera_frame=m.frame),
    }


def p1(cell: CellConfig, hand: str, error: PointingError, rng: np.random.Generator, planes: dict[str, Workplane],
       progress: Progress, samples: int = 100) -> dict[str, Any]:  # fmt: skip
    """Ten targets, ``samples`` gesture points each, per workplane definition; the error in the
    camera frame (3-D, against the true target) and in the workplane frame (z = 0)."""
    out: dict[str, Any] = {"definitions": {}, "targets": []}
    camera_from_true = cell.camera.camera_from_workplane
    seed = int(rng.integers(2**32))
    for name, plane in planes.items():
        # the same gestures for both definitions (common random numbers): they differ only
        # by the workplane
        pointer = Pointer(cell, plane, np.random.default_rng(seed))
        per_target = []
        for k, target in enumerate(P1_TARGETS):
            progress(f"P1 {hand} {name} target {k + 1}/{len(P1_TARGETS)}")
            points = pointer.gesture(hand, target, error, samples)
            truth_cam = camera_from_true.apply([target[0], target[1], 0.0])
            cam = np.array([math.dist(p.p_camera, truth_cam) for p in points])
            wp = np.array([math.dist(p.p_workplane[:2], target) for p in points])
            mean_xy = np.mean([p.p_workplane[:2] for p in points], axis=0)
            per_target.append({"target": list(target), "camera_cm": _stats(cam), "workplane_cm": _stats(wp),
                               "mean_point": [round(float(v), 4) for v in mean_xy]})  # fmt: skip
        out["definitions"][name] = {
            "camera": {
                "mean_cm": _mean(per_target, "camera_cm", "mean"),
                "std_cm": _mean(per_target, "camera_cm", "std"),
            },
            "workplane": {
                "mean_cm": _mean(per_target, "workplane_cm", "mean"),
                "std_cm": _mean(per_target, "workplane_cm", "std"),
            },
        }
        if name == "aruco":
            out["targets"] = per_target
    aruco = out["definitions"]["aruco"]["camera"]
    out["mean_cm"], out["std_cm"] = aruco["mean_cm"], aruco["std_cm"]
    # as a selection: each target's held gesture snapped to the nearest of the ten targets
    chosen = [_nearest(P1_TARGETS, t["mean_point"]) for t in out["targets"]]
    p1_judged = judged([Selection(str(k), str(c)) for k, c in enumerate(chosen)])
    out.update({k: p1_judged[k] for k in ("right_rate", "wrong_rate", "questions_per_selection")})
    defs = out["definitions"]
    out["workplane_minus_camera_cm"] = round(defs["aruco"]["workplane"]["mean_cm"] - aruco["mean_cm"], 3)
    out["aruco_minus_clicked_cm"] = round(aruco["mean_cm"] - defs["clicked"]["camera"]["mean_cm"], 3)
    return out


def _nearest(points: list[tuple[float, float]], xy: list[float]) -> int:
    return min(range(len(points)), key=lambda i: math.dist(points[i], xy))


def _stats(errors_m: np.ndarray) -> dict[str, float]:
    return {"mean": round(float(errors_m.mean()) * 100, 3), "std": round(float(errors_m.std()) * 100, 3)}


def _mean(rows: list[dict[str, Any]], key: str, stat: str) -> float:
    return round(float(np.mean([r[key][stat] for r in rows])), 3)


def _select(pointer: Pointer, strategy: GestureToObject | GestureToArea, hand: str,
            target: tuple[float, float], error: PointingError, goal: SnapGoal, meant: str,
            before: Callable[[float], None] | None = None) -> tuple[Selection, SnapResult | None]:  # fmt: skip
    """One selection: the operator points until the strategy answers (at most 3 s). An
    unsure answer is a question: the operator names the one meant when it is one of the two
    asked about (one question), else the cell asks again and gives up (``MAX_QUESTIONS``)."""
    answer: list[SnapResult | None] = []
    stamps: list[float] = []

    def step(point: GesturePoint) -> bool:
        if not stamps:
            strategy.reset(goal, point.stamp - 1e-6)
        stamps.append(point.stamp)
        if before is not None:
            before(point.stamp)
        outcome = strategy.step(point.stamp)
        if outcome is None:
            return False
        answer.append(outcome if isinstance(outcome, SnapResult) else None)
        return True

    pointer.gesture(hand, target, error, 3 * 30, until=step)
    result = answer[0] if answer else None
    if result is None:
        return Selection(meant, None), None
    if result.unsure:
        asked = [b.id for b in result.posterior[:2]]
        if meant in asked:
            return Selection(meant, meant, questions=1), result
        return Selection(meant, None, questions=MAX_QUESTIONS), result
    return Selection(meant, result.target_id, latency_s=stamps[-1] - stamps[0]), result


def p2(cell: CellConfig, hand: str, error: PointingError, rng: np.random.Generator, plane: Workplane,
       progress: Progress, selections: int = 10) -> dict[str, Any]:  # fmt: skip
    """Four bolts in a square of side l; ``selections`` per bolt and side; success = the
    snapped bolt is the one pointed at."""
    pointer = Pointer(cell, plane, rng)
    rates: dict[str, dict[str, float]] = {}
    by_side: dict[str, list[Selection]] = {}
    for side_cm in P2_SIDES_CM:
        bolts = p2_bolts(side_cm / 100)
        inputs = pointer.inputs
        strategy = GestureToObject(snap_context(cell, inputs, areas={}))
        dets = [(bid, (x, y, 0.0)) for bid, (x, y) in bolts.items()]

        def detect(now: float, dets: list[Any] = dets, inputs: SnapInputs = inputs) -> None:
            inputs.set_detections([Detection("big_bolt", bid, p, 0.9, now) for bid, p in dets])

        rates[str(side_cm)] = {}
        judged_side = by_side[str(side_cm)] = []
        for bolt, at in bolts.items():
            progress(f"P2 {hand} l={side_cm} cm {bolt}")
            made = [_select(pointer, strategy, hand, at, error, SnapGoal(TargetType.OBJECT), bolt, detect)[0]
                    for _ in range(selections)]  # fmt: skip
            rates[str(side_cm)][bolt] = sum(s.chosen == bolt for s in made) / selections
            judged_side += made
    small = [s for s in ("10", "8", "6", "4", "2")]
    overall = {b: round(float(np.mean([rates[s][b] for s in small])), 3) for b in ("B1", "B2", "B3", "B4")}
    every = [s for made in by_side.values() for s in made]
    return {"rates": rates, "small_spacing_rates": overall, **judged(every),
            "judged_by_side_cm": {side: judged(made) for side, made in by_side.items()}}  # fmt: skip


def p3(cell: CellConfig, hand: str, error: PointingError, rng: np.random.Generator, plane: Workplane,
       progress: Progress, gestures: int = 10) -> dict[str, Any]:  # fmt: skip
    """Square areas of side l tiling the board, all present; ``gestures`` at each area;
    success = the area pointed at is selected (the nearest-centre fallback counted)."""
    pointer = Pointer(cell, plane, rng)
    out: dict[str, Any] = {"rates": {}, "fallback": {}, "maps": {}, "offsets_cm": {}, "judged_by_side_cm": {}}
    every: list[Selection] = []
    for side_cm in P3_SIDES_CM:
        tiles = p3_tiles(side_cm / 100)
        areas = {a.id: a for a in tiles}
        strategy = GestureToArea(snap_context(cell, pointer.inputs, areas=areas))
        ok = fallbacks = total = 0
        cells: list[dict[str, Any]] = []
        offsets = []
        made: list[Selection] = []
        for k, area in enumerate(tiles):
            progress(f"P3 {hand} l={side_cm} cm area {k + 1}/{len(tiles)}")
            hits = 0
            for _ in range(gestures):
                selection, result = _select(pointer, strategy, hand, area.center, error, SnapGoal(TargetType.AREA),
                                            area.id)  # fmt: skip
                made.append(selection)
                total += 1
                if result is None:
                    continue
                fallbacks += result.fallback
                hits += selection.chosen == area.id
                mean = np.mean(result.samples, axis=0)
                offsets.append([float(mean[0] - area.center[0]), float(mean[1] - area.center[1])])
            ok += hits
            cells.append({"center": list(area.center), "rate": hits / gestures})
        key = str(side_cm)
        out["rates"][key] = round(ok / total, 4)
        out["fallback"][key] = round(fallbacks / total, 4)
        out["maps"][key] = cells
        out["offsets_cm"][key] = np.round(np.mean(offsets, axis=0) * 100, 2).tolist() if offsets else None
        out["judged_by_side_cm"][key] = judged(made)
        every += made
    out.update(judged(every))
    return out


# The paper's integration failures: ghost and misclassified detections, and a few grasp and
# control failures.
P4_ERRORS = DetectorErrors(noise_m=0.003, miss_rate=0.02, ghost_rate=0.05, misclass_rate=0.06)
P4_GRASP_FAIL_RATE = 0.05


def p4(cell: CellConfig, hand: str, progress: Progress, runs: int = 4, seed: int = 0,
       features: frozenset[str] = frozenset(), calibration: OperatorCalibration | None = None,
       error: PointingError | None = None) -> dict[str, Any]:  # fmt: skip
    """T1, T2 and T3 with the paper's pointing (or ``error``) and a detector making ghosts and
    misclassifications; success rates of the picks, and of the places and gives; the tasks
    done on another target than the one meant, and the questions asked per task."""
    counts = {"pick": [0, 0], "place": [0, 0], "give": [0, 0]}
    tasks = wrong = questions = 0
    per_flow: dict[str, dict[str, float]] = {}
    robot_failures: dict[str, int] = {}  # the robot's own reasons, as it said them
    for flow in ("t1_sort", "t2_group", "t3_give"):
        flow_counts = {"pick": [0, 0], "place": [0, 0], "give": [0, 0]}
        for r in range(runs):
            progress(f"P4 {hand} {flow} run {r + 1}/{runs}")
            scenario = load_scenario(PROTOCOLS / f"{flow}_{hand}.yaml")
            faults = Faults(grasp_fail_rate=P4_GRASP_FAIL_RATE, rng=np.random.default_rng(seed * 100 + r + 7))
            scenario = dataclasses.replace(
                scenario, seed=seed * 100 + r, pointing=error or PointingError.paper(hand, cell.operator.handedness),
                detector=P4_ERRORS, faults=faults, cell=featured(scenario.cell, features, calibration),
            )  # fmt: skip
            result = run(scenario)
            tasks += sum(1 for e in result["expectations"] if "skill" in e and (e.get("target") or e.get("area")))
            wrong += len(wrong_targets(scenario.script, result["skills"], scenario.cell))
            questions += sum(e["kind"] == "question" for e in result["events"])
            for skill in result["skills"]:
                if skill["ok"] is False:
                    robot_failures[skill["reason"]] = robot_failures.get(skill["reason"], 0) + 1
            for e in result["expectations"]:
                if "skill" in e and (e.get("target") or e.get("area")):
                    for c in (flow_counts, counts):
                        c[e["skill"]][0] += e["ok"]
                        c[e["skill"]][1] += 1
        per_flow[flow] = {k: round(v[0] / v[1], 3) for k, v in flow_counts.items() if v[1]}
    place_give = [counts["place"][0] + counts["give"][0], counts["place"][1] + counts["give"][1]]
    return {
        "pick": round(counts["pick"][0] / counts["pick"][1], 3) if counts["pick"][1] else None,
        "place_and_give": round(place_give[0] / place_give[1], 3) if place_give[1] else None,
        "counts": {"pick": counts["pick"], "place_and_give": place_give},  # [successes, trials]
        "flows": per_flow,
        "runs": runs,
        "detector_errors": dataclasses.asdict(P4_ERRORS),
        "grasp_fail_rate": P4_GRASP_FAIL_RATE,
        "tasks": tasks,
        "wrong_rate": round(wrong / tasks, 4) if tasks else None,
        "questions_per_selection": round(questions / tasks, 4) if tasks else None,
        "robot_failures": dict(sorted(robot_failures.items(), key=lambda kv: -kv[1])),
    }


def wrong_targets(script: list[Any], skills: list[dict[str, Any]], cell: CellConfig) -> list[dict[str, Any]]:
    """The skills started on another target than the one the operator meant: the target of
    their latest gesture at an object (a pick, a give) or an area (a place) before it
    started, or of their latest words naming one (an area, or a class with one object of it
    on the board) if those came later."""
    from app.sim.cell import Point, Say
    from modalities.speech import UtteranceParser

    parser = UtteranceParser(cell)
    meanings: list[tuple[float, str]] = []  # (when, object or area id), in script order
    for action in sorted(script, key=lambda a: a.at):
        if isinstance(action, Point) and action.means is not None:
            meanings.append((action.at, action.means))
        elif isinstance(action, Say):
            u = parser.parse(action.text)
            of_class = [o.id for o in cell.objects if o.class_id == u.object_class]
            if u.area is not None:
                meanings.append((action.at, u.area))
            elif len(of_class) == 1:
                meanings.append((action.at, of_class[0]))
    wrong = []
    for s in skills:
        place = s["skill"] == "place"
        target = s.get("area") if place else s.get("target")
        if target is None:
            continue
        before = [m for t, m in meanings if t <= s["t"] and (m in cell.areas) == place]
        if before and before[-1] != target:
            wrong.append({**s, "meant": before[-1]})
    return wrong
