"""The evaluation report: Markdown tables with the paper's figure beside ours, and plots."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle

from app.evaluation import paper
from app.evaluation.layouts import BOARD, P1_TARGETS, P2_SIDES_CM, P3_SIDES_CM

COLOURS = {"right": "#c0392b", "left": "#2471a3"}


def write(results: dict[str, Any], out: Path, model: dict[str, Any]) -> list[Path]:
    """Writes ``report.md`` and the plots into ``out``; returns the files written."""
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    lines = ["# Evaluation on the simulated cell, beside the paper", ""]
    lines += [f"Seed {results['seed']}; hands: {', '.join(results['hands'])}. Every protocol runs the simulated "
              "camera, the real refinery and the real snap strategies (P4: the whole decision layer).", ""]  # fmt: skip
    lines += _model_section(model)
    lines += _verdicts(results)
    lines += _beyond(results)
    if "p1" in results:
        lines += _p1(results["p1"])
        files += [_plot_p1_errors(results["p1"], out), _plot_p1_offsets(results["p1"], out)]
    if "p2" in results:
        lines += _p2(results["p2"])
        files.append(_plot_p2(results["p2"], out))
    if "p3" in results:
        lines += _p3(results["p3"])
        files.append(_plot_p3(results["p3"], out))
    if "p4" in results:
        lines += _p4(results["p4"])
        files.append(_plot_p4(results["p4"], out))
    report = out / "report.md"
    report.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [report, *files]


def _model_section(model: dict[str, Any]) -> list[str]:
    lines = ["## The pointing error model", "",
             "A bias field plus noise (app/sim/operator.py, `PointingError`): along the pointing direction "
             "`bias + overshoot * (d - 0.6 m)` (d: the target's distance from the shoulder on the board), across it "
             "`lateral` (mirrored between the hands), a random offset per gesture, per-frame noise moving the wrist. "
             "Fitted per hand by `python -m app evaluate fit`: a seeded random search on a fast surrogate of the "
             "pipeline, corrected twice by running the real protocols on the best candidate.", "",
             "| hand | bias (cm) | overshoot (cm/m) | lateral (cm) | per gesture (cm) | held, P1 (cm) "
             "| per frame (cm) |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for hand, e in model.items():
        cm = {k: v * 100 for k, v in e.items() if k.endswith("_m") or k == "overshoot"}
        lines.append(f"| {hand} | {cm['bias_m']:.1f} | {cm['overshoot']:.1f} | {cm['lateral_m']:.1f} | "
                     f"{cm['gesture_sd_m']:.1f} | {cm['held_sd_m']:.1f} | {cm['noise_m']:.1f} |")  # fmt: skip
    return [*lines, ""]


def verdicts(results: dict[str, Any]) -> list[tuple[str, str, str, str, bool]]:
    """Each of our figures against the paper's, as the evaluation's acceptance reads: P1 means
    inside the paper's range, P2 and P3 rates within 10 points, P4 rates inside the range or the
    range overlapping our 95 % interval. Rows: (figure, hand, paper, ours, met)."""
    rows: list[tuple[str, str, str, str, bool]] = []
    for hand, r in results.get("p1", {}).items():
        lo, hi = paper.P1_MEAN_CM[hand]
        rows.append(("P1 mean error (cm)", hand, _range((lo, hi)), f"{r['mean_cm']:.2f}", lo <= r["mean_cm"] <= hi))
    for hand, r in results.get("p2", {}).items():
        for bolt, ref in paper.P2[hand].items():
            if ref is not None:
                ours = r["small_spacing_rates"][bolt]
                rows.append((f"P2 {bolt}, l <= 10 cm", hand, f"{ref:.0%}", f"{ours:.0%}", abs(ours - ref) <= 0.10))
    for hand, r in results.get("p3", {}).items():
        for side, ref in paper.P3[hand].items():
            ours = r["rates"][side]
            rows.append((f"P3 {side} cm areas", hand, f"{ref:.0%}", f"{ours:.0%}", abs(ours - ref) <= 0.10))
    for hand, r in results.get("p4", {}).items():
        for key in ("pick", "place_and_give"):
            lo, hi = paper.P4[hand][key]
            ci = wilson(*r["counts"][key])
            met = lo <= r[key] <= hi or (ci[0] <= hi and lo <= ci[1])
            rows.append((f"P4 {key.replace('_', ' ')}", hand, _range((lo, hi), True),
                         f"{r[key]:.0%} ({ci[0]:.0%}-{ci[1]:.0%})", met))  # fmt: skip
    return rows


def _verdicts(results: dict[str, Any]) -> list[str]:
    rows = verdicts(results)
    if not rows:
        return []
    met = sum(r[4] for r in rows)
    lines = ["## Against the paper", "",
             f"{met} of {len(rows)} figures meet the acceptance (P1 means inside the paper's range; P2 and P3 "
             "rates within 10 points; P4 inside the range, or the range within our 95 % interval).", "",
             "| figure | hand | paper | ours | met |", "|---|---|---|---|---|"]  # fmt: skip
    lines += [f"| {f} | {h} | {p} | {o} | {'yes' if ok else '**no**'} |" for f, h, p, o, ok in rows]
    return [*lines, ""]


# The goals beyond the paper (on the simulated cell, both hands, every feature on).
GOALS_P1_CM = {"right": 1.5, "left": 2.5}
GOAL_LATENCY_S = 0.3


def goals(results: dict[str, Any]) -> list[tuple[str, str, str, str, bool]]:
    """Each goal beyond the paper against our figure: (goal, hand, target, ours, met)."""
    rows: list[tuple[str, str, str, str, bool]] = []
    for hand, r in results.get("p1", {}).items():
        ours = r["mean_cm"]
        rows.append(("P1 mean error (cm)", hand, f"<= {GOALS_P1_CM[hand]}", f"{ours:.2f}", ours <= GOALS_P1_CM[hand]))
    for hand, r in results.get("p2", {}).items():
        j = r["judged_by_side_cm"]["4"]
        rows += [("P2 at 4 cm: right selections", hand, ">= 95 %", f"{j['right_rate']:.1%}", j["right_rate"] >= 0.95),
                 ("P2 at 4 cm: wrong selections", hand, "<= 1 %", f"{j['wrong_rate']:.1%}", j["wrong_rate"] <= 0.01),
                 ("P2 at 4 cm: questions per selection", hand, "<= 1", f"{j['questions_per_selection']:.2f}",
                  j["questions_per_selection"] <= 1.0)]  # fmt: skip
    for hand, r in results.get("p3", {}).items():
        rows.append(("P3 at 10 cm", hand, ">= 95 %", f"{r['rates']['10']:.1%}", r["rates"]["10"] >= 0.95))
        if hand == "right":
            rows.append(("P3 at 5 cm", hand, ">= 80 %", f"{r['rates']['5']:.1%}", r["rates"]["5"] >= 0.80))
    for hand, r in results.get("p4", {}).items():
        done = r["counts"]["pick"][0] + r["counts"]["place_and_give"][0]
        tasks = r["counts"]["pick"][1] + r["counts"]["place_and_give"][1]
        rows.append(("P4 tasks done right", hand, ">= 95 %", f"{done / tasks:.1%}", done / tasks >= 0.95))
        rows.append(("P4 tasks on a wrong target", hand, "none", f"{r['wrong_rate']:.1%}", r["wrong_rate"] == 0))
    for hand in results.get("hands", []):
        values = [v for name in ("p2", "p3") for v in results.get(name, {}).get(hand, {}).get("latencies_s", [])]
        if values:
            median = float(np.median(values))
            rows.append(("median time from a held gesture to a clear selection (s)", hand, f"< {GOAL_LATENCY_S}",
                         f"{median:.3f}", median < GOAL_LATENCY_S))  # fmt: skip
    return rows


def _beyond(results: dict[str, Any]) -> list[str]:
    """What the operator meant against what was selected, the questions asked, and the goals."""
    features = results.get("features", [])
    on = ", ".join(features) if features else "none (the paper's system)"
    lines = ["## Beyond the paper: what was meant, what was selected", "",
             f"Features on: {on} "
             "(`--features`; `--compare` runs each). A wrong selection is one the robot would move to "
             "although the operator meant another target; a question (\"The left or the right big bolt?\") is "
             "answered by the simulated operator, who knows what they meant; the time is from a held gesture's first "
             "point to a selection made without a question.", "",
             "| protocol | hand | right | wrong | questions per selection | median time (s) |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    for name in ("p1", "p2", "p3", "p4"):
        for hand, r in results.get(name, {}).items():
            lat = (r.get("selection_latency_s") or {}).get("median")
            right = r.get("right_rate")
            if name == "p4":
                done = r["counts"]["pick"][0] + r["counts"]["place_and_give"][0]
                right = done / max(1, r["counts"]["pick"][1] + r["counts"]["place_and_give"][1])
            lines.append(f"| {name.upper()} | {hand} | {_pct(right)} | {_pct(r.get('wrong_rate'))} | "
                         f"{r['questions_per_selection']:.2f} | {'-' if lat is None else f'{lat:.3f}'} |")  # fmt: skip
    if "calibration" in results:
        arms = [f"{h}: {c['model']}, {c['residual_cm']:.1f} cm left at the spots, spread {c['gesture_sd_cm']:.1f} cm"
                for h, c in results["calibration"].items()]  # fmt: skip
        lines += ["", "The simulated operator's calibration (9 printed targets, 2 careful and 2 quick gestures each): "
                  + "; ".join(arms) + "."]  # fmt: skip
    rows = goals(results)
    if rows and features:
        met = sum(r[4] for r in rows)
        lines += ["", f"Goals: {met} of {len(rows)} met.", "", "| goal | hand | target | ours | met |",
                  "|---|---|---|---|---|"]  # fmt: skip
        lines += [f"| {g} | {h} | {t} | {o} | {'yes' if ok else '**no**'} |" for g, h, t, o, ok in rows]
    lines += ["", "These are simulated figures: the operator's error model was fitted to the paper's (see above), "
              "and a calibration or a posterior tuned on it is only as good as that model is true of a real "
              "operator.", ""]  # fmt: skip
    return lines


def headline(name: str, r: dict[str, Any]) -> str:
    """A protocol's figures for one hand in one line, as the terminal shows it when the
    protocol ends."""
    if name == "p1":
        line = f"mean error {r['mean_cm']:.2f} cm (sd {r['std_cm']:.2f})"
    elif name == "p2":
        line = "small spacing: " + ", ".join(f"{b} {v:.0%}" for b, v in r["small_spacing_rates"].items())
    elif name == "p3":
        line = "areas " + ", ".join(f"{side} cm {v:.0%}" for side, v in r["rates"].items())
    else:
        line = f"pick {r['pick']:.0%}, place and give {r['place_and_give']:.0%}"
    if r.get("wrong_rate") is not None and "questions_per_selection" in r:
        line += f"; wrong {r['wrong_rate']:.1%}, {r['questions_per_selection']:.2f} questions per selection"
    return line


def terminal_tables(results: dict[str, Any]) -> list[str]:
    """The acceptance ("Against the paper") and, with features on, the goals, as aligned
    text for the terminal (the same rows as ``report.md``)."""
    lines: list[str] = []
    rows = verdicts(results)
    if rows:
        met = sum(r[4] for r in rows)
        lines += [f"Against the paper: {met} of {len(rows)} figures meet the acceptance", ""]
        lines += _aligned(["figure", "hand", "paper", "ours", "met"],
                          [[f, h, p, o, "yes" if ok else "NO"] for f, h, p, o, ok in rows])  # fmt: skip
    targets = goals(results) if results.get("features") else []
    if targets:
        met = sum(r[4] for r in targets)
        lines += ["", f"Beyond the paper: {met} of {len(targets)} goals met", ""]
        lines += _aligned(["goal", "hand", "target", "ours", "met"],
                          [[g, h, t, o, "yes" if ok else "NO"] for g, h, t, o, ok in targets])  # fmt: skip
    return lines


def _aligned(header: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    return ["  " + "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
            for r in [header, ["-" * w for w in widths], *rows]]  # fmt: skip


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{v * 100:.1f} %"


def write_comparison(compared: list[tuple[str, dict[str, Any]]], out: Path) -> Path:
    """``comparison.md``: for every figure, the paper's, ours with no feature, with each, with all."""
    out.mkdir(parents=True, exist_ok=True)
    names = [n for n, _ in compared]
    first = compared[0][1]
    lines = ["# The paper, our reproduction, and each feature beyond it", "",
             f"Seed {first['seed']}, the same for every column; `none` is the paper's system (the reproduction).", "",
             "| figure | hand | paper | " + " | ".join(names) + " |",
             "|---|---|---|" + "---|" * len(names)]  # fmt: skip

    def row(title: str, hand: str, ref: str, value: Any) -> None:
        cells = []
        for _, r in compared:
            try:
                cells.append(value(r, hand))
            except (KeyError, TypeError):
                cells.append("-")
        lines.append(f"| {title} | {hand} | {ref} | " + " | ".join(cells) + " |")

    for hand in first["hands"]:
        if "p1" in first:
            row("P1 mean error (cm)", hand, _range(paper.P1_MEAN_CM[hand]), lambda r, h: f"{r['p1'][h]['mean_cm']:.2f}")
        if "p2" in first:
            ref = ", ".join(f"{b} {v:.0%}" for b, v in paper.P2[hand].items() if v is not None)
            row("P2, l <= 10 cm, mean of the bolts", hand, ref,
                lambda r, h: f"{np.mean(list(r['p2'][h]['small_spacing_rates'].values())):.0%}")  # fmt: skip
            row("P2 at 4 cm: right", hand, "-", lambda r, h: _pct(_at4(r, h)["right_rate"]))
            row("P2 at 4 cm: wrong", hand, "-", lambda r, h: _pct(_at4(r, h)["wrong_rate"]))
            row("P2 at 4 cm: questions", hand, "-", lambda r, h: f"{_at4(r, h)['questions_per_selection']:.2f}")
        if "p3" in first:
            for side in ("20", "10", "5"):
                row(
                    f"P3 {side} cm areas",
                    hand,
                    f"{paper.P3[hand][side]:.0%}",
                    lambda r, h, s=side: f"{r['p3'][h]['rates'][s]:.0%}",
                )
        if "p4" in first:
            row("P4 pick", hand, _range(paper.P4[hand]["pick"], True), lambda r, h: f"{r['p4'][h]['pick']:.0%}")
            row("P4 place and give", hand, _range(paper.P4[hand]["place_and_give"], True),
                lambda r, h: f"{r['p4'][h]['place_and_give']:.0%}")  # fmt: skip
        for name in ("p2", "p3", "p4"):
            if name in first:
                row(f"{name.upper()} wrong selections", hand, "-", lambda r, h, n=name: _pct(r[n][h]["wrong_rate"]))
                row(f"{name.upper()} questions per selection", hand, "-",
                    lambda r, h, n=name: f"{r[n][h]['questions_per_selection']:.2f}")  # fmt: skip
        row(
            "median time to a clear selection (s)",
            hand,
            "0.5 (15 samples at 30 Hz)",
            _median_latency,
        )
    lines += ["", "Simulated evidence: the operator's error model was fitted to the paper's figures.", ""]
    path = out / "comparison.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _median_latency(results: dict[str, Any], hand: str) -> str:
    values = [v for n in ("p2", "p3") if n in results for v in results[n][hand]["latencies_s"]]
    return f"{np.median(values):.3f}" if values else "-"


def _at4(results: dict[str, Any], hand: str) -> dict[str, Any]:
    judged: dict[str, Any] = results["p2"][hand]["judged_by_side_cm"]["4"]
    return judged


def _range(r: tuple[float, float], pct: bool = False) -> str:
    return f"{r[0] * 100:.1f}-{r[1] * 100:.1f} %" if pct else f"{r[0]:.1f}-{r[1]:.1f}"


def _p1(p1: dict[str, Any]) -> list[str]:
    lines = ["## P1: accuracy (10 targets, 100 samples each)", "",
             "| figure | hand | paper | ours |", "|---|---|---|---|"]  # fmt: skip
    for hand, r in p1.items():
        d = r["definitions"]
        lines += [
            f"| mean error, camera frame (ArUco workplane), cm | {hand} | {_range(paper.P1_MEAN_CM[hand])} | "
            f"{r['mean_cm']:.2f} |",
            f"| mean error, camera frame (clicked corners), cm | {hand} | {_range(paper.P1_MEAN_CM[hand])} | "
            f"{d['clicked']['camera']['mean_cm']:.2f} |",
            f"| std of error, cm | {hand} | ~{paper.P1_STD_CM} | {r['std_cm']:.2f} |",
            f"| workplane frame minus camera frame, cm | {hand} | ~{paper.P1_WORKPLANE_MINUS_CAMERA_CM} | "
            f"{r['workplane_minus_camera_cm']:+.2f} |",
            f"| ArUco minus clicked corners, cm | {hand} | < {paper.P1_ARUCO_VS_CLICKED_CM} apart | "
            f"{r['aruco_minus_clicked_cm']:+.2f} |",
        ]  # fmt: skip
    lines += ["", "![P1 error per target](p1_error_per_target.png)", "",
              "![P1 offsets over the board](p1_offsets.png)", ""]  # fmt: skip
    return lines


def _p2(p2: dict[str, Any]) -> list[str]:
    lines = ["## P2: pick flow (four bolts in a square of side l, 10 selections per bolt and side)", "",
             "| bolt | hand | paper, l in {10, 8, 6, 4, 2} cm | ours | ours, l >= 20 cm (paper 100 %) |",
             "|---|---|---|---|---|"]  # fmt: skip
    for hand, r in p2.items():
        for bolt in ("B1", "B2", "B3", "B4"):
            ref = paper.P2[hand][bolt]
            large = np.mean([r["rates"][s][bolt] for s in ("40", "30", "20")])
            ref_text = f"{ref * 100:.0f} %" if ref is not None else "not given (overshoot helps)"
            lines.append(f"| {bolt} | {hand} | {ref_text} | {r['small_spacing_rates'][bolt] * 100:.0f} % | "
                         f"{large * 100:.0f} % |")  # fmt: skip
    return [*lines, "", "B1, B2: the row nearer the camera (the overshoot's side); B1, B3 on the operator's right.",
            "", "![P2 success vs spacing](p2_success.png)", ""]  # fmt: skip


def _p3(p3: dict[str, Any]) -> list[str]:
    lines = ["## P3: place flow (areas of side l tiling the board, 10 gestures each)", "",
             "| area side | hand | paper | ours | nearest-centre fallbacks | mean offset (x, y) cm |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    for hand, r in p3.items():
        for side in ("20", "10", "5"):
            off = r["offsets_cm"][side]
            ours, ref = r["rates"][side] * 100, paper.P3[hand][side] * 100
            lines.append(f"| {side} cm | {hand} | {ref:.1f} % | {ours:.1f} % | "
                         f"{r['fallback'][side] * 100:.1f} % | ({off[0]:+.1f}, {off[1]:+.1f}) |")  # fmt: skip
    return [*lines, "", "The paper moved three areas over the board; here every area of the tiling is present at "
            "once, a stricter test (an error in any direction picks a neighbour).", "",
            "![P3 success maps](p3_maps.png)", ""]  # fmt: skip


def wilson(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval (95 % by default) of a success rate, in 0..1."""
    if trials <= 0:
        raise ValueError(f"trials must be positive, got {trials}")
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


def _interval(counts: list[int]) -> str:
    lo, hi = wilson(*counts)
    return f"{counts[0]}/{counts[1]}, {lo * 100:.0f}-{hi * 100:.0f} %"


def _p4(p4: dict[str, Any]) -> list[str]:
    lines = ["## P4: integration task flows (T1, T2, T3; the detector with ghosts and misclassifications)", "",
             "| success | hand | paper | ours | ours: trials, 95 % interval | T1 | T2 | T3 |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for hand, r in p4.items():
        f = r["flows"]
        lines.append(
            f"| pick | {hand} | {_range(paper.P4[hand]['pick'], True)} | {r['pick'] * 100:.1f} % | "
            f"{_interval(r['counts']['pick'])} | "
            f"{f['t1_sort'].get('pick', 0) * 100:.0f} % | {f['t2_group'].get('pick', 0) * 100:.0f} % | - |"
        )
        lines.append(
            f"| place and give | {hand} | {_range(paper.P4[hand]['place_and_give'], True)} | "
            f"{r['place_and_give'] * 100:.1f} % | {_interval(r['counts']['place_and_give'])} | "
            f"{f['t1_sort'].get('place', 0) * 100:.0f} % | "
            f"{f['t2_group'].get('place', 0) * 100:.0f} % | {f['t3_give'].get('give', 0) * 100:.0f} % |"
        )
    errors = next(iter(p4.values()))["detector_errors"]
    first = next(iter(p4.values()))
    failed = "; ".join(f"{hand}: " + (", ".join(f"{n} {reason}" for reason, n in r["robot_failures"].items()) or "none")
                       for hand, r in p4.items())  # fmt: skip
    lines += ["", f"The robot's own failures, by the reason it gave (the physics Panda decides them): {failed}."]
    return [*lines, "", f"Detector errors: {errors}; grasps fail at random at {first['grasp_fail_rate']:.0%}; "
            f"{first['runs']} runs of each flow per hand (the paper: 4 rounds per side). With so few trials a "
            "rate is known to about +-15 points (the interval column); `--runs N` narrows it.",
            "", "![P4 success](p4_success.png)", ""]  # fmt: skip


def _plot_p1_errors(p1: dict[str, Any], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(9, 4))
    n = len(P1_TARGETS)
    for k, (hand, r) in enumerate(p1.items()):
        means = [t["camera_cm"]["mean"] for t in r["targets"]]
        stds = [t["camera_cm"]["std"] for t in r["targets"]]
        x = np.arange(n) + (k - 0.5) * 0.38
        ax.bar(x, means, 0.36, yerr=stds, capsize=3, color=COLOURS[hand], label=f"{hand} hand (ours)")
        lo, hi = paper.P1_MEAN_CM[hand]
        ax.axhspan(lo, hi, color=COLOURS[hand], alpha=0.15, label=f"paper's mean, {hand}")
    ax.set_xticks(range(n), [f"T{i + 1}\n({x:.2f}, {y:.2f})" for i, (x, y) in enumerate(P1_TARGETS)], fontsize=7)
    ax.set_ylabel("error, camera frame (cm)")
    ax.set_title("P1: pointing error per target (bars: mean, whiskers: std over 100 samples)")
    ax.legend(fontsize=8, ncol=2)
    return _save(fig, out / "p1_error_per_target.png")


def _plot_p1_offsets(p1: dict[str, Any], out: Path) -> Path:
    return _save(p1_offsets_figure(p1), out / "p1_offsets.png")


def p1_offsets_figure(p1: dict[str, Any]) -> Any:
    """P1's targets and each hand's mean gestured point over the board (the legend below it)."""
    fig, ax = plt.subplots(figsize=(7, 6.2))
    ax.add_patch(Rectangle((0, 0), *BOARD, fill=False, lw=1.5))
    for hand, r in p1.items():
        for t in r["targets"]:
            (x, y), (mx, my) = t["target"], t["mean_point"]
            ax.annotate("", (mx, my), (x, y), arrowprops={"arrowstyle": "->", "color": COLOURS[hand], "lw": 1.6})
        ax.plot([], [], color=COLOURS[hand], label=f"{hand} hand: target -> mean gestured point")
    xs, ys = zip(*P1_TARGETS, strict=True)
    ax.plot(xs, ys, "k+", ms=10, label="targets")
    ax.text(0.40, 0.66, "operator's side", ha="center")
    ax.text(0.40, -0.06, "camera's side", ha="center")
    ax.set_xlim(-0.05, 0.85)
    ax.set_ylim(-0.1, 0.72)
    ax.set_aspect("equal")
    ax.set_xlabel("workplane x (m)")
    ax.set_ylabel("workplane y (m)")
    ax.set_title("P1: where the gestures land (mostly bias: overshoot, hands mirrored)")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=3)  # below: it covers no label
    fig.tight_layout()
    return fig


def _plot_p2(p2: dict[str, Any], out: Path) -> Path:
    fig, axes = plt.subplots(1, len(p2), figsize=(5.5 * len(p2), 4), squeeze=False)
    for ax, (hand, r) in zip(axes[0], p2.items(), strict=True):
        for bolt, style in zip(("B1", "B2", "B3", "B4"), ("o-", "s-", "^--", "v--"), strict=True):
            ax.plot(P2_SIDES_CM, [r["rates"][str(s)][bolt] * 100 for s in P2_SIDES_CM], style, label=bolt)
            ref = paper.P2[hand][bolt]
            if ref is not None:
                ax.axhline(ref * 100, ls=":", color=ax.lines[-1].get_color(), label=f"{bolt} paper (l <= 10)")
        ax.invert_xaxis()
        ax.set_xlabel("square side l (cm)")
        ax.set_ylabel("success (%)")
        ax.set_ylim(-5, 105)
        ax.set_title(f"P2, {hand} hand")
        ax.legend(fontsize=7)
    return _save(fig, out / "p2_success.png")


def _plot_p3(p3: dict[str, Any], out: Path) -> Path:
    hands = list(p3)
    fig, axes = plt.subplots(len(hands), len(P3_SIDES_CM), figsize=(4.2 * len(P3_SIDES_CM), 3.4 * len(hands)),
                             squeeze=False)  # fmt: skip
    for row, hand in enumerate(hands):
        for col, side_cm in enumerate(P3_SIDES_CM):
            ax = axes[row][col]
            side = side_cm / 100
            for c in p3[hand]["maps"][str(side_cm)]:
                (x, y), rate = c["center"], c["rate"]
                ax.add_patch(
                    Rectangle((x - side / 2, y - side / 2), side, side, color=plt.cm.RdYlGn(rate), ec="white", lw=0.3)
                )
            ax.set_xlim(0, BOARD[0])
            ax.set_ylim(0, BOARD[1])
            ax.set_aspect("equal")
            ax.set_title(f"{hand}, l = {side_cm} cm: {p3[hand]['rates'][str(side_cm)] * 100:.0f} % "
                         f"(paper {paper.P3[hand][str(side_cm)] * 100:.0f} %)", fontsize=9)  # fmt: skip
            ax.tick_params(labelsize=7)
    sm = plt.cm.ScalarMappable(cmap=plt.cm.RdYlGn)
    fig.colorbar(sm, ax=axes, label="success rate per area", shrink=0.7)
    fig.suptitle("P3: area selection success over the board (operator at the top, camera at the bottom)")
    return _save(fig, out / "p3_maps.png", tight=False)


def _plot_p4(p4: dict[str, Any], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4))
    labels = [(h, k) for h in p4 for k in ("pick", "place_and_give")]
    for i, (hand, key) in enumerate(labels):
        ax.bar(i, p4[hand][key] * 100, width=0.55, color=COLOURS[hand], alpha=0.9, zorder=2)
        lo_ci, hi_ci = wilson(*p4[hand]["counts"][key])
        ax.errorbar(i, p4[hand][key] * 100, yerr=[[(p4[hand][key] - lo_ci) * 100], [(hi_ci - p4[hand][key]) * 100]],
                    color="k", capsize=4, lw=1, zorder=4)  # fmt: skip
        lo, hi = paper.P4[hand][key]
        ax.plot([i - 0.45, i + 0.45], [lo * 100, lo * 100], "k-", lw=1.2, zorder=3)
        ax.plot([i - 0.45, i + 0.45], [hi * 100, hi * 100], "k-", lw=1.2, zorder=3)
        ax.fill_between([i - 0.45, i + 0.45], lo * 100, hi * 100, color="0.85", alpha=0.8, zorder=3)
    ax.set_xticks(range(len(labels)), [f"{h}\n{k.replace('_', ' ')}" for h, k in labels])
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 105)
    ax.set_title("P4: task flow success (bars: ours, 95 % interval; grey: the paper's range)")
    return _save(fig, out / "p4_success.png")


def _save(fig: Any, path: Path, tight: bool = True) -> Path:
    if tight:
        fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
