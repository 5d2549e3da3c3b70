"""Fitting the simulated operator's pointing error (``PointingError``) to the paper.

`python -m app evaluate fit` searches, per hand, the bias field (``bias_m``, ``overshoot``,
``lateral_m``) and the spreads (``held_sd_m`` for P1's long held pointing at markers,
``gesture_sd_m`` for the quick selection gestures of P2-P4; the per-frame ``noise_m`` is set so
that the buffered points spread about 0.5 cm, the paper's P1 standard deviation) that best reproduce
the paper's P1 mean error, P3 success rates (20, 10 and 5 cm areas) and P2 success rates
(the bolts the paper reports for small spacings, and 100 % for l >= 20 cm). It uses a fast
surrogate of the pipeline (the gestured mean is the target plus the bias field plus the
gesture's random offset; the rendering and refinery add about a millimetre, see P1 with the
exact operator), seeded. The surrogate misses what the rendering, the refinery's buffers and the
snap strategies' consistency checks do, so the search is corrected by the pipeline itself (space
mapping): the best candidate is run through the real protocols (shortened), the differences
between their figures and the surrogate's are added to the surrogate, and the search runs again.
The result is copied into ``app/sim/operator.py`` (``PAPER_FIT``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.evaluation import paper
from app.evaluation.layouts import P1_TARGETS, p2_bolts, p3_tiles
from app.sim.operator import PointingError

NOISE_M = 0.008  # per frame; the buffer of 5 brings it to about 0.4 cm, the paper's spread ~0.5


def surrogate(
    cell: CellConfig, hand: str, error: PointingError, rng: np.random.Generator, n: int = 40
) -> dict[str, Any]:
    body = cell.operator
    sd = np.hypot(error.gesture_sd_m, error.noise_m / np.sqrt(15))
    # P1: the error of the buffered points, one held gesture per target
    p1 = []
    for t in P1_TARGETS:
        b = error.bias(body, hand, t)
        g = rng.normal(0, error.held_sd_m, (n, 2)) + rng.normal(0, error.noise_m / np.sqrt(5), (n, 2))
        p1.append(np.linalg.norm(b + g, axis=1).mean())
    # P3: tiled areas; success when the selection mean falls in the area
    p3 = {}
    for side_cm in (20, 10, 5):
        hits = []
        for a in p3_tiles(side_cm / 100):
            m = np.asarray(a.center) + error.bias(body, hand, a.center) + rng.normal(0, sd, (n, 2))
            inside = (np.abs(m - a.center) <= side_cm / 200).all(axis=1)
            hits.append(inside.mean())
        p3[str(side_cm)] = float(np.mean(hits))
    # P2: the nearest bolt within 10 cm is the one pointed at
    p2: dict[str, list[float]] = {b: [] for b in ("B1", "B2", "B3", "B4")}
    large: list[float] = []
    for side_cm in (40, 30, 20, 10, 8, 6, 4, 2):
        bolts = p2_bolts(side_cm / 100)
        names, xy = list(bolts), np.array(list(bolts.values()))
        for name, at in bolts.items():
            m = np.asarray(at) + error.bias(body, hand, at) + rng.normal(0, sd, (n, 2))
            d = np.linalg.norm(m[:, None, :] - xy[None], axis=2)
            ok = (np.array(names)[d.argmin(axis=1)] == name) & (d.min(axis=1) <= cell.snap.max_object_distance_m)
            (large if side_cm >= 20 else p2[name]).append(float(ok.mean()))
    return {"p1_mean_cm": float(np.mean(p1)) * 100, "p3": p3, "p2": {k: float(np.mean(v)) for k, v in p2.items()},
            "p2_large": float(np.mean(large))}  # fmt: skip


def loss(result: dict[str, Any], hand: str, error: PointingError | None = None) -> float:
    lo, hi = paper.P1_MEAN_CM[hand]
    terms = [((result["p1_mean_cm"] - (lo + hi) / 2) / 0.1) ** 2]
    terms += [((result["p3"][k] - paper.P3[hand][k]) / 0.05) ** 2 for k in ("20", "10", "5")]
    terms += [((result["p2_large"] - paper.P2_LARGE_SPACING) / 0.03) ** 2]
    if error is not None:  # the paper: "mostly bias, not noise": a prior on the held spread
        terms.append((error.held_sd_m / 0.01) ** 2)
    terms += [((result["p2"][b] - v) / 0.05) ** 2 for b, v in paper.P2[hand].items() if v is not None]
    return float(sum(terms))


Figures = dict[str, Any]


def combine(a: Figures, b: Figures, sign: float = 1.0) -> Figures:
    """``a + sign * b`` figure by figure (nested dicts of numbers, the surrogate's layout)."""
    return {k: combine(v, b[k], sign) if isinstance(v, dict) else v + sign * b[k] for k, v in a.items()}


def pipeline(cell: CellConfig, hand: str, error: PointingError, seed: int) -> Figures:
    """The surrogate's figures measured through the whole pipeline (simulated camera, refinery,
    strategies), with shortened protocols: 40 samples per P1 target, 5 selections per P2 bolt and
    side, 3 gestures per P3 area."""
    from app.evaluation import protocols

    def quiet(_: str) -> None:
        pass

    rng = np.random.default_rng(seed)
    planes = protocols.workplanes(cell, rng)
    r1 = protocols.p1(cell, hand, error.held(), rng, planes, quiet, samples=40)
    r2 = protocols.p2(cell, hand, error, rng, planes["aruco"], quiet, selections=5)
    r3 = protocols.p3(cell, hand, error, rng, planes["aruco"], quiet, gestures=3)
    large = [v for side, rates in r2["rates"].items() if int(side) >= 20 for v in rates.values()]
    return {"p1_mean_cm": r1["mean_cm"], "p3": dict(r3["rates"]), "p2": dict(r2["small_spacing_rates"]),
            "p2_large": float(np.mean(large))}  # fmt: skip


def fit(
    cell: CellConfig, hand: str, candidates: int = 600, seed: int = 0, corrections: int = 0
) -> tuple[PointingError, dict[str, Any]]:
    """The pointing error of ``hand`` that best reproduces the paper: a surrogate search, then
    ``corrections`` rounds of correcting the surrogate by the pipeline and searching again. The
    best candidate and its figures (the surrogate's, corrected; ``pipeline``: the last pipeline
    run's, when there was one)."""
    shift: Figures | None = None
    pipe: Figures | None = None
    for round_ in range(corrections + 1):
        error, figures = search(cell, hand, candidates, seed, shift)
        if round_ == corrections:
            break
        pipe = pipeline(cell, hand, error, seed)
        shift = combine(pipe, surrogate(cell, hand, error, np.random.default_rng(seed + 1)), -1.0)
    return error, {**figures, **({"pipeline": pipe} if pipe is not None else {})}


def search(
    cell: CellConfig, hand: str, candidates: int, seed: int, shift: Figures | None = None
) -> tuple[PointingError, dict[str, Any]]:
    """Random search of the pointing error of ``hand``, then a local refinement around the
    best; the best candidate and its surrogate figures (plus ``shift``, the pipeline's
    correction, when given)."""

    def evaluate(error: PointingError) -> tuple[float, Figures]:
        result = surrogate(cell, hand, error, np.random.default_rng(seed + 1))
        if shift is not None:
            result = combine(result, shift)
        return loss(result, hand, error), result

    rng = np.random.default_rng(seed)
    best: tuple[float, PointingError, dict[str, Any]] | None = None
    scale = 1.0 if hand == cell.operator.handedness else 2.0
    for _ in range(candidates):
        error = PointingError(
            bias_m=float(rng.uniform(0.0, 0.04 * scale)),
            overshoot=float(rng.uniform(0.0, 0.12 * scale)),
            lateral_m=float(rng.uniform(-0.03, 0.03) * scale),
            gesture_sd_m=float(rng.uniform(0.003, 0.04)),
            noise_m=NOISE_M,
            held_sd_m=float(rng.uniform(0.0, 0.015)),
        )
        value, result = evaluate(error)
        if best is None or value < best[0]:
            best = (value, error, result)
    assert best is not None
    for _ in range(candidates // 2):  # then refine around the best
        _, e, _ = best
        error = replace(
            e,
            bias_m=max(0.0, e.bias_m + float(rng.normal(0, 0.004))),
            overshoot=max(0.0, e.overshoot + float(rng.normal(0, 0.01))),
            lateral_m=e.lateral_m + float(rng.normal(0, 0.004)),
            gesture_sd_m=max(0.001, e.gesture_sd_m + float(rng.normal(0, 0.003))),
            held_sd_m=max(0.0, e.held_sd_m + float(rng.normal(0, 0.002))),
        )
        value, result = evaluate(error)
        if value < best[0]:
            best = (value, error, result)
    value, error, result = best
    return replace(error), {**result, "loss": value}
