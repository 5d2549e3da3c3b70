"""Point-in-polygon for the workplane outline (a real polygon test, not a bounding box)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def points_in_polygon(points: ArrayLike, polygon: ArrayLike) -> NDArray[np.bool_]:
    """Which 2-D points (N, 2) lie inside the simple polygon (M, 2) (even-odd rule).

    Points exactly on an edge may fall either way; NaN points are outside.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    poly = np.asarray(polygon, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise ValueError(f"polygon needs at least 3 (x, y) vertices, got {poly.tolist()}")
    x, y = p[:, 0:1], p[:, 1:2]
    x0, y0 = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    straddles = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    crossings = (straddles & (x < x_cross)).sum(axis=1)
    inside: NDArray[np.bool_] = (crossings % 2) == 1
    return inside


def point_in_polygon(x: float, y: float, polygon: list[tuple[float, float]]) -> bool:
    """:func:`points_in_polygon` for one point in plain Python (the refinery's per-frame path)."""
    inside = False
    x0, y0 = polygon[-1]
    for x1, y1 in polygon:
        if (y1 > y) != (y0 > y) and x < x1 + (y - y1) * (x0 - x1) / (y0 - y1):
            inside = not inside
        x0, y0 = x1, y1
    return inside
