"""A simulated operator's pointing calibration: the simulated operator (the paper's fitted
pointing error) holds gestures at the calibration spots through the whole perception pipeline
(:class:`~app.evaluation.pointer.Pointer`), and each arm's correction is fitted on them."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from app.cell import CellConfig
from app.evaluation.pointer import Pointer
from app.sim.operator import PointingError
from modalities.pointing_calibration import (
    HELD_PER_SPOT,
    QUICK_PER_SPOT,
    SPOTS,
    ArmGestures,
    OperatorCalibration,
    fit_operator,
)
from modalities.workplane import Workplane

Progress = Callable[[str], None]
HELD_POINTS = 15  # gesture points of one held gesture (the paper's N)


def collect(cell: CellConfig, workplane: Workplane, hands: list[str], errors: dict[str, PointingError],
            rng: np.random.Generator, progress: Progress | None = None) -> dict[str, ArmGestures]:  # fmt: skip
    """Per arm, at each of ``SPOTS``: ``HELD_PER_SPOT`` careful gestures held on the printed
    target (the error model's held pointing, as in P1) and ``QUICK_PER_SPOT`` quick ones."""
    pointer = Pointer(cell, workplane, rng)
    collected: dict[str, ArmGestures] = {}
    for hand in hands:
        gestures = collected[hand] = ArmGestures()
        for k, spot in enumerate(SPOTS):
            if progress is not None:
                progress(f"calibration {hand} hand: spot {k + 1}/{len(SPOTS)} at ({spot[0]:.2f}, {spot[1]:.2f})")
            for held in [True] * HELD_PER_SPOT + [False] * QUICK_PER_SPOT:
                error = errors[hand].held() if held else errors[hand]
                points = pointer.gesture(hand, spot, error, HELD_POINTS)
                if not points:
                    continue  # every sample dropped (off the board): that gesture is not kept
                xy = np.array([p.xy for p in points])
                mean = (float(xy[:, 0].mean()), float(xy[:, 1].mean()))
                gestures.add(spot, mean, float(xy.std(axis=0).mean()), held)
    return collected


def simulated(cell: CellConfig, workplane: Workplane, name: str, hands: list[str], errors: dict[str, PointingError],
              seed: int, progress: Progress | None = None) -> OperatorCalibration:  # fmt: skip
    """The calibration of the simulated operator pointing with ``errors`` (per hand)."""
    collected = collect(cell, workplane, hands, errors, np.random.default_rng(seed), progress)
    return fit_operator(name, collected)
