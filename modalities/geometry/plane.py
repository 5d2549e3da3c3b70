"""Planes ``n . p + d = 0`` and rays meeting them, with guards instead of guesses."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

PARALLEL_EPS = 1e-6  # |cos| between ray and plane below this: parallel (about 0.00006 deg)


class RayOutcome(IntEnum):
    """Why a ray did or did not give a point on the plane."""

    HIT = 0
    NOT_FINITE = 1  # NaN or inf in the origin or the through-point
    DEGENERATE = 2  # origin and through-point coincide: no direction
    PARALLEL = 3  # the ray runs along the plane
    POINTING_AWAY = 4  # the plane is behind the origin


@dataclass(frozen=True)
class Plane:
    """The plane ``normal . p + offset = 0``; ``normal`` is a unit (3,) vector."""

    normal: FloatArray
    offset: float

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=np.float64).reshape(-1)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or not np.isfinite(self.offset):
            raise ValueError(f"plane needs a finite 3-vector normal and offset, got {n}, {self.offset}")
        norm = float(np.linalg.norm(n))
        if norm < 1e-12:
            raise ValueError(f"plane normal must not be zero, got {n.tolist()}")
        object.__setattr__(self, "normal", n / norm)
        object.__setattr__(self, "offset", float(self.offset) / norm)

    @staticmethod
    def from_points(points: ArrayLike) -> PlaneFit:
        """Plane through 3 points (exact) or the least-squares plane of 4 or more.

        The normal follows the right-hand rule over the first three points
        (``(p1 - p0) x (p2 - p0)``) and is kept on that side by the least-squares fit.

        Raises:
            ValueError: fewer than 3 points, non-finite values, or (nearly) collinear points.
        """
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) < 3 or not np.all(np.isfinite(p)):
            raise ValueError(f"need at least 3 finite 3-D points, got {p.tolist()}")
        hint = np.cross(p[1] - p[0], p[2] - p[0])
        scale = max(float(np.ptp(p, axis=0).max()), 1e-12)
        if np.linalg.norm(hint) < 1e-9 * scale * scale and len(p) == 3:
            raise ValueError(f"points are collinear, no plane: {p.tolist()}")
        centroid = p.mean(axis=0)
        if len(p) == 3:
            normal = hint
        else:
            _, singular, vt = np.linalg.svd(p - centroid)
            if singular[1] < 1e-9 * scale:
                raise ValueError(f"points are collinear, no plane: {p.tolist()}")
            normal = vt[2]
            if np.dot(normal, hint) < 0:
                normal = -normal
        normal = normal / np.linalg.norm(normal)
        plane = Plane(normal, -float(normal @ centroid))
        residuals = plane.signed_distance(p)
        return PlaneFit(plane, float(np.sqrt(np.mean(residuals**2))), float(np.abs(residuals).max()))

    def signed_distance(self, points: ArrayLike) -> FloatArray:
        """Distances (...) of points (..., 3) from the plane, positive on the normal's side."""
        return np.asarray(points, dtype=np.float64) @ self.normal + self.offset

    def flipped(self) -> Plane:
        return Plane(-self.normal, -self.offset)

    def facing(self, point: ArrayLike) -> Plane:
        """This plane with its normal turned towards ``point``'s side."""
        return self.flipped() if self.signed_distance(point) < 0 else self


@dataclass(frozen=True)
class PlaneFit:
    """A fitted plane and how far the points were from it (metres)."""

    plane: Plane
    rms_residual_m: float
    max_residual_m: float


@dataclass(frozen=True)
class RayHit:
    point: FloatArray  # (3,) on the plane
    t: float  # point = origin + t * (through - origin)


@dataclass(frozen=True)
class RayMiss:
    reason: RayOutcome


def intersect_rays(
    plane: Plane, origins: ArrayLike, throughs: ArrayLike
) -> tuple[FloatArray, NDArray[np.int_], FloatArray]:
    """Where rays from ``origins`` through ``throughs`` (both (N, 3)) meet the plane.

    Returns:
        points (N, 3) (NaN where missed), outcomes (N,) as :class:`RayOutcome` values,
        and t (N,) so that ``point = origin + t * (through - origin)``.
    """
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    direction = np.asarray(throughs, dtype=np.float64).reshape(-1, 3) - o
    finite = np.isfinite(o).all(axis=1) & np.isfinite(direction).all(axis=1)
    length = np.sqrt((direction * direction).sum(axis=1))
    denom = direction @ plane.normal
    numer = -(o @ plane.normal + plane.offset)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = numer / denom
        parallel = np.abs(denom) <= PARALLEL_EPS * length
    outcome = np.full(len(o), RayOutcome.HIT, dtype=np.int_)
    outcome[~(t > 0)] = RayOutcome.POINTING_AWAY
    outcome[parallel] = RayOutcome.PARALLEL
    outcome[~(length > 1e-9)] = RayOutcome.DEGENERATE
    outcome[~finite] = RayOutcome.NOT_FINITE
    hit = outcome == RayOutcome.HIT
    t = np.where(hit, t, np.nan)
    points = o + t[:, None] * direction
    return points, outcome, t


def intersect_ray_xyz(
    normal: tuple[float, float, float],
    offset: float,
    origin: tuple[float, float, float],
    through: tuple[float, float, float],
) -> tuple[RayOutcome, float, float, float]:
    """:func:`intersect_rays` for one ray in plain Python (the refinery's per-frame path).

    Returns:
        (outcome, x, y, z) of the hit; NaN coordinates unless the outcome is HIT.
    """
    nan = math.nan
    ox, oy, oz = origin
    dx, dy, dz = through[0] - ox, through[1] - oy, through[2] - oz
    if not all(map(math.isfinite, (ox, oy, oz, dx, dy, dz))):
        return RayOutcome.NOT_FINITE, nan, nan, nan
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not length > 1e-9:
        return RayOutcome.DEGENERATE, nan, nan, nan
    nx, ny, nz = normal
    denom = nx * dx + ny * dy + nz * dz
    if abs(denom) <= PARALLEL_EPS * length:
        return RayOutcome.PARALLEL, nan, nan, nan
    t = -(nx * ox + ny * oy + nz * oz + offset) / denom
    if not t > 0:
        return RayOutcome.POINTING_AWAY, nan, nan, nan
    return RayOutcome.HIT, ox + t * dx, oy + t * dy, oz + t * dz


def intersect_ray(plane: Plane, origin: ArrayLike, through: ArrayLike) -> RayHit | RayMiss:
    """The ray from ``origin`` through ``through`` (each (3,)) on the plane, or why not."""
    points, outcome, t = intersect_rays(plane, origin, through)
    if outcome[0] != RayOutcome.HIT:
        return RayMiss(RayOutcome(int(outcome[0])))
    return RayHit(points[0], float(t[0]))
