"""Where in a place area to put an object down: the free spot farthest from what lies there."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

from modalities.cell import PlaceArea

IN_THE_WAY_M = 0.05  # an object lying this far outside an area can still be in the way at its edge


def free_spot(area: PlaceArea, occupied: Iterable[tuple[float, float]], margin_m: float = 0.03,
              reachable: Callable[[tuple[float, float]], bool] = lambda _: True) -> tuple[float, float]:  # fmt: skip
    """A point of ``area`` (workplane x, y) as far as possible from the ``occupied`` points
    inside it or within ``IN_THE_WAY_M`` of its edges, keeping ``margin_m`` from its edges, among
    the points the robot reaches (``reachable``; all of them when it reaches none); the centre
    when there are none."""
    reach = (area.size[0] / 2 + IN_THE_WAY_M, area.size[1] / 2 + IN_THE_WAY_M)
    near = [p for p in occupied if abs(p[0] - area.center[0]) <= reach[0] and abs(p[1] - area.center[1]) <= reach[1]]
    if not near:
        return area.center
    half_x, half_y = max(area.size[0] / 2 - margin_m, 0.0), max(area.size[1] / 2 - margin_m, 0.0)
    steps = 7
    xs = [area.center[0] - half_x + 2 * half_x * i / (steps - 1) for i in range(steps)]
    ys = [area.center[1] - half_y + 2 * half_y * j / (steps - 1) for j in range(steps)]
    grid = [(x, y) for x in xs for y in ys]
    within = [p for p in grid if reachable(p)] or grid
    best, best_d = area.center, -1.0
    for x, y in within:
        d = min(math.dist((x, y), p) for p in near) - 1e-6 * math.dist((x, y), area.center)  # ties: central
        if d > best_d:
            best, best_d = (x, y), d
    return best
