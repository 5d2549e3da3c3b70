"""Point-in-polygon for the workplane outline (a real polygon test, not a bounding box)."""

from __future__ import annotations

import math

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


def dilated(polygon: list[tuple[float, float]], margin: float) -> list[tuple[float, float]]:
    """A convex polygon with every edge moved ``margin`` outwards (metres; its corners on the
    bisectors, as far as keeps each edge at that distance).

    Raises:
        ValueError: a negative margin, or fewer than three corners.
    """
    if margin < 0 or len(polygon) < 3:
        raise ValueError(f"dilated: needs a margin >= 0 and 3 corners or more, got {margin} and {len(polygon)}")
    if margin == 0:
        return list(polygon)
    n = len(polygon)
    area = sum(polygon[i][0] * polygon[(i + 1) % n][1] - polygon[(i + 1) % n][0] * polygon[i][1] for i in range(n))
    turn = 1.0 if area > 0 else -1.0  # counter-clockwise: outward normals point right of each edge
    normals = []
    for i in range(n):
        (x0, y0), (x1, y1) = polygon[i], polygon[(i + 1) % n]
        length = math.hypot(x1 - x0, y1 - y0) or 1.0
        normals.append((turn * (y1 - y0) / length, -turn * (x1 - x0) / length))
    out = []
    for i in range(n):
        (ax, ay), (bx, by) = normals[i - 1], normals[i]  # the edges before and after corner i
        scale = margin / max(1e-9, 1 + ax * bx + ay * by)
        out.append((polygon[i][0] + (ax + bx) * scale, polygon[i][1] + (ay + by) * scale))
    return out


def point_in_polygon(x: float, y: float, polygon: list[tuple[float, float]]) -> bool:
    """:func:`points_in_polygon` for one point in plain Python (the refinery's per-frame path)."""
    inside = False
    x0, y0 = polygon[-1]
    for x1, y1 in polygon:
        if (y1 > y) != (y0 > y) and x < x1 + (y - y1) * (x0 - x1) / (y0 - y1):
            inside = not inside
        x0, y0 = x1, y1
    return inside
