"""A posterior over a selection's candidates, from where the operator points.

The mean ``m`` of a gesture's points falls about the spot meant with the operator's spread
(:class:`~modalities.pointing_calibration.PointingModel`, per arm; after a calibration, what
is left of their error). For a candidate object at ``t`` the likelihood is the normal density
of ``m`` about ``t``; for an area, the operator may mean any spot in it: the density is the
normal's mass over the area divided by its size. A "nothing" hypothesis (pointing at none of
them: uniform over the part of the board the candidates leave free) keeps a gesture far
from every candidate from selecting the least far one. The prior is the detections'
confidence (speech has already narrowed the candidates to a named class or group).

The strategy selects as soon as one candidate's posterior reaches ``threshold``; never below.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

XY = tuple[float, float]
NOTHING = "nothing"


@dataclass(frozen=True)
class Candidate:
    """Something the operator may mean: an object (its centre) or an area (``size``: its
    sides, workplane x and y, metres)."""

    id: str
    xy: XY
    prior: float = 1.0
    size: XY | None = None
    class_id: str | None = None


class Belief(NamedTuple):
    """A candidate and its posterior probability."""

    id: str
    p: float
    xy: XY
    class_id: str | None = None


def _phi(z: float) -> float:
    return 0.5 * (1.0 + math.erf(z / math.sqrt(2.0)))


def likelihood(c: Candidate, mean: XY, sd_m: float) -> float:
    """The density of the gesture mean ``mean`` if ``c`` is meant (per square metre)."""
    if c.size is None:
        d2 = (mean[0] - c.xy[0]) ** 2 + (mean[1] - c.xy[1]) ** 2
        return math.exp(-d2 / (2 * sd_m**2)) / (2 * math.pi * sd_m**2)
    mass = 1.0
    for axis in (0, 1):
        lo, hi = c.xy[axis] - c.size[axis] / 2, c.xy[axis] + c.size[axis] / 2
        mass *= _phi((hi - mean[axis]) / sd_m) - _phi((lo - mean[axis]) / sd_m)
    return mass / (c.size[0] * c.size[1])


def posterior(candidates: Sequence[Candidate], mean: XY, sd_m: float, *, board_area_m2: float,
              nothing_prior: float = 0.05) -> tuple[tuple[Belief, ...], float]:  # fmt: skip
    """The candidates' posterior, most probable first, and the probability that none is meant.

    Args:
        mean: the gesture mean, workplane x, y.
        sd_m: the spread of such a mean about the spot meant, per axis.
        board_area_m2: the board's area (the "nothing" hypothesis is uniform over it).
        nothing_prior: the prior of pointing at none of the candidates.

    Raises:
        ValueError: a spread or board area that is not a positive number.
    """
    if not (sd_m > 0 and math.isfinite(sd_m)):
        raise ValueError(f"sd_m must be a positive number of metres, got {sd_m!r}")
    if not board_area_m2 > 0:
        raise ValueError(f"board_area_m2 must be positive, got {board_area_m2!r}")
    total_prior = sum(max(c.prior, 0.0) for c in candidates) or 1.0
    weights = [(1 - nothing_prior) * max(c.prior, 0.0) / total_prior * likelihood(c, mean, sd_m) for c in candidates]
    covered = sum(c.size[0] * c.size[1] for c in candidates if c.size is not None)  # areas tiling the board: 1
    nothing = nothing_prior * max(0.0, 1 - covered / board_area_m2) / board_area_m2
    z = sum(weights) + nothing
    beliefs = sorted((Belief(c.id, w / z, c.xy, c.class_id) for c, w in zip(candidates, weights, strict=True)),
                     key=lambda b: (-b.p, b.id))  # fmt: skip
    return tuple(beliefs), nothing / z


def describe(beliefs: Sequence[Belief], nothing: float, limit: int = 3) -> str:
    """ "bb1 0.97, bb2 0.03" (the most probable ``limit``, and nothing when it counts)."""
    parts = [f"{b.id} {b.p:.2f}" for b in beliefs[:limit]]
    if nothing >= 0.01:
        parts.append(f"{NOTHING} {nothing:.2f}")
    return ", ".join(parts)
