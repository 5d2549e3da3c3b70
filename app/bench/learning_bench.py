"""``python -m app bench learning``: what learning the operator does to the questions.

Sessions on the cell as it is: the simulated operator picks the first six graspable objects
of the cell in turn by pointing (saying "pick", then "place" into an area), twice round, with
exact or the paper's pointing, one seed per session, learning on and off (``snap.learn``).
Per pick it counts whether the cell asked a question, whether the pick went to the object
pointed at, and whether it was picked at all; "asked from the 6th" is the rate over the
picks after five.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.sim.cell import Point, Say, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.session import simulated_session

ROUND_S = 14.0  # one pick and one place
OBJECTS = 6
AFTER = 5  # picks learned from before "asked from the 6th" counts


def session(cell: CellConfig, pointing: PointingError, hand: str, seed: int) -> list[dict[str, Any]]:
    """One session's picks: ``{"meant", "picked", "asked"}`` each (picked None: no pick)."""
    graspable = [o.id for o in cell.objects if cell.classes[o.class_id].graspable][:OBJECTS]
    area = list(cell.areas)[-1 if hand == "right" else 0]
    order = graspable * 2
    script: list[Say | Point] = []
    for i, obj in enumerate(order):
        t = i * ROUND_S
        script += [Say(t, "pick"), Point(t + 0.5, obj, 3.0), Say(t + 7.0, "place"), Point(t + 7.5, area, 2.5)]
    operator = SimulatedOperator(cell, hand, pointing, script, np.random.default_rng(seed))
    s = simulated_session(cell, operator, seed=seed)
    s.run_until(len(order) * ROUND_S + 5.0)
    picks: list[dict[str, Any]] = [{"meant": obj, "picked": None, "asked": False} for obj in order]
    for e in s.events.of("question"):
        picks[min(int(e.t // ROUND_S), len(order) - 1)]["asked"] = True
    for h in s.sim.robot.history:
        pick = picks[min(int(h["t"] // ROUND_S), len(order) - 1)]
        if h["skill"] == "pick" and pick["picked"] is None:
            pick["picked"] = h["target"]
    return picks


def run(cell: CellConfig, seeds: int = 4, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    rows = []
    for kind, hand in (("exact", "right"), ("paper", "right"), ("paper", "left")):
        pointing = PointingError.exact() if kind == "exact" else PointingError.paper(hand, cell.operator.handedness)
        for learn in (False, True):
            if progress is not None:
                progress(f"{kind} pointing, {hand} hand, learning {'on' if learn else 'off'}: {seeds} sessions")
            c = dataclasses.replace(cell, snap=dataclasses.replace(cell.snap, learn=learn))
            picks = [session(c, pointing, hand, seed) for seed in range(seeds)]
            later = [p for s in picks for p in s[AFTER:]]
            every = [p for s in picks for p in s]
            rows.append({
                "pointing": kind, "hand": hand, "learn": learn, "sessions": seeds,
                "first_asked": sum(s[0]["asked"] for s in picks),
                "asked_from_6th": round(sum(p["asked"] for p in later) / len(later), 3),
                "wrong": sum(p["picked"] is not None and p["picked"] != p["meant"] for p in every),
                "not_picked": sum(p["picked"] is None for p in every),
                "picks": len(every),
            })  # fmt: skip
    return {"rows": rows}
