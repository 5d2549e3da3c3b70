"""Simulated object detection from the world state (workplane frame, as the localiser gives
it): position noise, misses, ghosts and misclassifications at configurable rates (all off by
default, each per detector run: the cell runs it on every ``perception.detect_every``-th
frame), seeded."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from app.sim.world import World
from modalities.detection import Detection


@dataclass(frozen=True)
class DetectorErrors:
    noise_m: float = 0.0  # position noise, each axis on the board
    miss_rate: float = 0.0  # chance an object is not seen in a run
    ghost_rate: float = 0.0  # chance per run of one ghost detection somewhere on the board
    misclass_rate: float = 0.0  # chance an object is reported as another class


class SimulatedDetector:
    def __init__(
        self,
        world: World,
        board_size: tuple[float, float],
        classes: Sequence[str],
        errors: DetectorErrors | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.world = world
        self.board_size = board_size
        self.classes = list(classes)
        self.errors = errors or DetectorErrors()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._misclassified: dict[str, str] = {}

    def detect(self, now: float) -> list[Detection]:
        e, rng = self.errors, self.rng
        seen: list[tuple[str, str, tuple[float, float], float]] = []  # class, id, board xy, score
        for o in self.world.on_table():
            if e.miss_rate and rng.random() < e.miss_rate:
                continue
            x, y = o.xy
            if e.noise_m:
                x, y = x + rng.normal(0, e.noise_m), y + rng.normal(0, e.noise_m)
            cls = o.class_id
            if e.misclass_rate and rng.random() < e.misclass_rate:
                cls = self._misclassified.setdefault(o.id, str(rng.choice([c for c in self.classes if c != cls])))
            seen.append((cls, o.id, (x, y), 0.9))
        if e.ghost_rate and rng.random() < e.ghost_rate:
            xy = (rng.uniform(0, self.board_size[0]), rng.uniform(0, self.board_size[1]))
            seen.append((str(rng.choice(self.classes)), "ghost", xy, 0.5))
        return [Detection(c, i, (x, y, 0.0), score, now) for c, i, (x, y), score in seen]
