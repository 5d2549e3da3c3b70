"""`python -m app evaluate p1|p2|p3|p4|all|fit [--hand right|left|both] [--seed N] [--features F] [--out DIR] [--json]`.

``--features`` switches on what goes beyond the paper (``none``: the paper's system, as it
was measured; ``all``; or some of ``calibration``, ``activation``, ``posterior``); with
``calibration`` the simulated operator is calibrated first (the dialogue of ``calibrate
operator --sim``, ``app.runtime.operator_calibration``, on its own seed stream) and the
protocols run with that calibration.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.cli.commands import add_command
from app.cli.options import (
    DEFAULT_CELL,
    Subparsers,
    add_markdown_option,
    at_least,
    features_list,
    output_file,
    output_folder,
    pointing_spec,
    print_json,
    written,
)
from app.errors import InputError
from app.evaluation import protocols
from app.evaluation.layouts import P1_TARGETS, P2_SIDES_CM, P3_SIDES_CM, p3_tiles
from app.runtime.operator_calibration import plan
from app.sim.operator import PAPER_FIT, PointingError, pointing_for, save_pointing
from app.sim.operator_calibration import simulated


class ProgressBar:
    """A one-line progress bar on stderr while a protocol runs (only when stderr is a
    terminal), and a line with its figures when it ends (always)."""

    def __init__(self, total: int) -> None:
        self.total, self.done, self.start = max(total, 1), 0, time.perf_counter()
        self.tty = sys.stderr.isatty()

    def __call__(self, label: str) -> None:
        self.done += 1
        if self.tty:
            filled = int(30 * self.done / self.total)
            elapsed = time.perf_counter() - self.start
            sys.stderr.write(f"\r[{'#' * filled}{'.' * (30 - filled)}] {100 * self.done / self.total:3.0f}% "
                             f"{elapsed:5.0f} s  {label:40.40s}")  # fmt: skip
            sys.stderr.flush()

    def finished(self, text: str) -> None:
        """A line of its own (the bar, when there is one, is drawn again below it)."""
        if self.tty:
            sys.stderr.write("\r\033[K")
        print(text, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.tty:
            sys.stderr.write("\n")
        print(f"evaluation done in {time.perf_counter() - self.start:.1f} s", file=sys.stderr)


def steps(which: list[str], hands: list[str], runs: int) -> int:
    per_hand = {
        "p1": 2 * len(P1_TARGETS),
        "p2": len(P2_SIDES_CM) * 4,
        "p3": sum(len(p3_tiles(s / 100)) for s in P3_SIDES_CM),
        "p4": 3 * runs,
    }
    return sum(per_hand[w] for w in which) * len(hands)


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    hands = ["right", "left"] if args.hand == "both" else [args.hand]
    if args.protocol == "fit":
        return fit(cell, hands, args)
    which = ["p1", "p2", "p3", "p4"] if args.protocol == "all" else [args.protocol]
    if args.compare and args.features:
        raise InputError("--compare runs without features, with each, and with all: leave out --features")
    runs = COMPARED if args.compare else [args.features]
    per_run = steps(which, hands, args.runs)
    bar = ProgressBar(sum(per_run + (len(plan(hands)) if "calibration" in f else 0) for f in runs))
    compared = [(label(f), evaluate(cell, which, hands, args, f, bar)) for f in runs]
    bar.close()
    from app.evaluation import report

    model = {h: dataclasses.asdict(_error(args, cell, h)) for h in hands}
    files = report.write(compared[-1][1], Path(args.out), model)
    if args.compare:
        files.insert(1, report.write_comparison(compared, Path(args.out)))
    if args.json:
        print_json({name: summary(r, judged=True) for name, r in compared} if args.compare else summary(compared[0][1]))
    else:
        from app.evaluation.report import terminal_tables

        for line in terminal_tables(compared[-1][1]):
            print(line)
        if args.compare:
            print("\n" + files[1].read_text(encoding="utf-8").split("\n\n", 2)[2].rstrip())
        print(f"\nreport: {files[0]}")
        for f in files[1:]:
            print(f"{'table' if f.suffix == '.md' else 'plot'}:   {f}")
    return 0


# --compare: the paper's system, each feature alone, and all of them, on the same seed
COMPARED = [frozenset(), *(frozenset([f]) for f in protocols.FEATURES), frozenset(protocols.FEATURES)]


def label(features: frozenset[str]) -> str:
    if not features:
        return "none"
    return "all" if features == frozenset(protocols.FEATURES) else ",".join(sorted(features))


def evaluate(cell: CellConfig, which: list[str], hands: list[str], args: argparse.Namespace,
             features: frozenset[str], bar: ProgressBar) -> dict[str, Any]:  # fmt: skip
    """The protocols ``which`` for ``hands`` with ``features`` on (seeded by ``--seed``)."""
    rng = np.random.default_rng(args.seed)
    planes = protocols.workplanes(cell, rng)
    results: dict[str, Any] = {"seed": args.seed, "hands": hands, "features": sorted(features)}
    errors = {h: _error(args, cell, h) for h in hands}  # a pointing file is read once
    calibration = None
    if "calibration" in features:  # the simulated operator's, on what perception believes the board is
        dialogue = simulated(cell, errors, args.seed + CALIBRATION_SEED, workplane=planes["aruco"],
                             progress=lambda d, _: bar(f"calibration: gesture {d.asked}/{len(d.asks)}"))  # fmt: skip
        calibration = dialogue.fit("simulated operator")
        results["calibration"] = {h: _arm_summary(c) for h, c in calibration.arms.items()}
        arms = "; ".join(f"{h} {c.model}, {c.residual_cm:.1f} cm left" for h, c in calibration.arms.items())
        bar.finished(f"{label(features):>11s} calibration: {arms}")
    used = protocols.featured(cell, features, calibration)
    from app.evaluation.report import headline

    for name in which:
        results[name] = {}
        for hand in hands:
            started = time.perf_counter()
            error = errors[hand]
            if name == "p1":  # the operator holds the arm on each marker (the paper's P1)
                results[name][hand] = protocols.p1(used, hand, error.held(), rng, planes, bar)
            elif name == "p2":
                results[name][hand] = protocols.p2(used, hand, error, rng, planes["aruco"], bar)
            elif name == "p3":
                results[name][hand] = protocols.p3(used, hand, error, rng, planes["aruco"], bar)
            else:
                results[name][hand] = protocols.p4(cell, hand, bar, runs=args.runs, seed=args.seed,
                                                   features=features, calibration=calibration, error=error)  # fmt: skip
            bar.finished(f"{label(features):>11s} {name.upper()} {hand:5s} ({time.perf_counter() - started:5.1f} s): "
                         f"{headline(name, results[name][hand])}")  # fmt: skip
    return results


def _error(args: argparse.Namespace, cell: CellConfig, hand: str) -> PointingError:
    """The simulated operator's pointing error for ``hand`` (``--pointing``)."""
    return pointing_for(args.pointing, hand, cell.operator.handedness)


CALIBRATION_SEED = 1000  # the calibration's random stream: apart from the protocols'


def _arm_summary(c: Any) -> dict[str, Any]:
    return {
        "model": c.model,
        "residual_cm": round(c.residual_cm, 3),
        "gesture_sd_cm": round(c.pointing.gesture_sd_m * 100, 3),
    }


def summary(results: dict[str, Any], judged: bool | None = None) -> dict[str, Any]:
    """The figures of ``--json``: rates in 0..1, errors in cm, times in seconds. With
    features on (or ``judged``), per protocol and hand also ``wrong_rate`` (selections or
    tasks on another target than the one meant) and ``questions_per_selection``, and
    ``selection_latency_s`` (its ``median``) per hand: from a held gesture's first point to a
    selection made without a question (P2 and P3). P4 gives, per hand, ``robot_failures``: the
    robot's own failures by the reason it gave. With no feature, the layout is otherwise the
    paper reproduction's, as it always was."""
    out: dict[str, Any] = {}
    for hand, r in results.get("p1", {}).items():
        out.setdefault("p1", {})[hand] = {
            "mean_cm": r["mean_cm"], "std_cm": r["std_cm"],
            "clicked_mean_cm": r["definitions"]["clicked"]["camera"]["mean_cm"],
            "workplane_mean_cm": r["definitions"]["aruco"]["workplane"]["mean_cm"],
        }  # fmt: skip
    for hand, r in results.get("p2", {}).items():
        out.setdefault("p2", {})[hand] = {"small_spacing": r["small_spacing_rates"], "by_side_cm": r["rates"]}
    for hand, r in results.get("p3", {}).items():
        out.setdefault("p3", {})[hand] = dict(r["rates"])
    for hand, r in results.get("p4", {}).items():
        out.setdefault("p4", {})[hand] = {"pick": r["pick"], "place_and_give": r["place_and_give"], "flows": r["flows"],
                                          "robot_failures": r["robot_failures"]}  # fmt: skip
    if not (judged if judged is not None else results.get("features")):
        return out
    latencies: dict[str, list[float]] = {}
    for name in ("p1", "p2", "p3", "p4"):
        for hand, r in results.get(name, {}).items():
            out[name][hand]["wrong_rate"] = r["wrong_rate"]
            out[name][hand]["questions_per_selection"] = r["questions_per_selection"]
            if "selection_latency_s" in r:
                out[name][hand]["selection_latency_s"] = r["selection_latency_s"]
                latencies.setdefault(hand, []).extend(r["latencies_s"])
    if latencies:
        out["selection_latency_s"] = {hand: protocols.latency(v) for hand, v in latencies.items()}
    return out


def fit(cell: CellConfig, hands: list[str], args: argparse.Namespace) -> int:
    from app.evaluation.fit import fit as run_fit

    results = {}
    fitted: dict[str, PointingError] = {}
    for hand in hands:
        print(f"fitting the {hand} hand ({args.candidates} candidates) ...", file=sys.stderr, flush=True)
        error, figures = run_fit(cell, hand, candidates=args.candidates, seed=args.seed, corrections=args.corrections)
        results[hand] = {"error": dataclasses.asdict(error), "surrogate": figures}
        fitted["dominant" if hand == cell.operator.handedness else "other"] = error
    if args.save:
        # ghost gestures are not fitted: the other hand keeps the paper model's rate; a hand not
        # fitted keeps the paper model
        models = {**PAPER_FIT, **fitted}
        models["other"] = dataclasses.replace(models["other"], ghost_rate=PAPER_FIT["other"].ghost_rate)
        note = f"Fitted by python -m app evaluate fit --seed {args.seed} ({', '.join(hands)}; the rest: the paper fit)."
        print(f"pointing model: {save_pointing(args.save, models, note)}", file=sys.stderr)
    if args.json:
        print_json(results)
    else:
        for hand, r in results.items():
            print(f"{hand}: PointingError(" + ", ".join(f"{k}={v:.4f}" for k, v in r["error"].items()) + ")")
            print("   surrogate (corrected): " + _fit_figures(r["surrogate"]))
            if "pipeline" in r["surrogate"]:
                print("   pipeline (last round): " + _fit_figures(r["surrogate"]["pipeline"]))
    return 0


def _fit_figures(f: dict[str, Any]) -> str:
    return (
        f"P1 mean {f['p1_mean_cm']:.2f} cm; P3 10 cm {f['p3']['10'] * 100:.0f} %, 5 cm {f['p3']['5'] * 100:.0f} %; "
        "P2 " + ", ".join(f"{b} {v * 100:.0f} %" for b, v in f["p2"].items())
    )


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app evaluate --help``)."""
    evaluate = add_command(sub, "evaluate")
    evaluate.add_argument("protocol", choices=["p1", "p2", "p3", "p4", "all", "fit"])
    evaluate.add_argument("--hand", choices=["right", "left", "both"], default="both", help="the pointing hands")
    evaluate.add_argument("--seed", type=at_least(0), default=0, help="seed of every random generator")
    evaluate.add_argument(
        "--out", type=output_folder, default="out/evaluation", help="report folder (default: %(default)s)"
    )
    evaluate.add_argument("--runs", type=at_least(1), default=4, help="P4: runs of each task flow per hand")
    evaluate.add_argument("--candidates", type=at_least(1), default=600, help="fit: candidates of the random search")
    evaluate.add_argument("--corrections", type=at_least(0), default=2,
                          help="fit: rounds of correcting the surrogate by the whole pipeline")  # fmt: skip
    evaluate.add_argument("--features", type=features_list, default=frozenset(),
                          help="beyond the paper: none (the paper's system, the default), all, or some of "
                          "calibration,activation,posterior")  # fmt: skip
    evaluate.add_argument("--compare", action="store_true",
                          help="run with no feature, each feature alone and all of them, on the same seed, and write "
                          "comparison.md beside the report (of all)")  # fmt: skip
    evaluate.add_argument("--pointing", type=pointing_spec, default="paper",
                          help="the simulated operator's pointing error: paper (the fit to the paper, the default) or "
                          "a pointing file (evaluate fit --save FILE)")  # fmt: skip
    evaluate.add_argument("--save", type=output_file(".yaml", ".yml"), metavar="FILE",
                          help="fit: write the fitted model here (demo, run, scenarios, evaluate take it)")  # fmt: skip
    evaluate.add_argument("--cell", default=str(DEFAULT_CELL), help="cell file")
    evaluate.add_argument("--json", action="store_true", help="print the figures as JSON")
    add_markdown_option(evaluate, "evaluate PROTOCOL")
    evaluate.set_defaults(run=written(main, _block, ["evaluate"]))


def _block(args: argparse.Namespace) -> str:
    """The document block ``--markdown`` writes: one per protocol, and one for a comparison."""
    return f"evaluate {args.protocol}" + (" --compare" if args.compare else "")
