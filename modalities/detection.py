"""Detected objects and the reference's detection filter.

A :class:`Detection` is one object instance seen by a detector, in the robot base frame. The
:class:`DetectionFilter` keeps those worth snapping to: accepted classes, inside the robot's
workspace bounds, fresh (seen within ``max_age_s``), and with same-class detections closer
than ``merge_radius_m`` merged into one (a detector seeing one bolt twice).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from modalities.schema import Section

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Detection:
    """One detected object.

    Attributes:
        class_id: the cell's class id (``big_bolt``).
        instance_id: the object's id (``bb1``), stable while it is tracked.
        p_base: (x, y, z) in the robot base frame, metres.
        score: detector confidence in [0, 1].
        stamp: when it was seen, seconds (the injected clock).
    """

    class_id: str
    instance_id: str
    p_base: Vec3
    score: float
    stamp: float


@dataclass(frozen=True)
class DetectionFilterParams:
    """``detection:`` in the cell configuration (reference defaults in brackets)."""

    accepted_classes: frozenset[str] | None = None  # None: every class of the cell
    x_range_m: tuple[float, float] = (0.30, 0.75)  # base frame
    y_range_m: tuple[float, float] = (-0.35, 0.35)
    max_age_s: float = 1.0
    merge_radius_m: float = 0.03

    @staticmethod
    def from_section(s: Section, known_classes: Iterable[str]) -> DetectionFilterParams:
        known = set(known_classes)
        accepted = s.raw("accepted_classes", "all")
        if accepted == "all":
            classes = None
        else:
            names = s.texts("accepted_classes")
            for name in names:
                if name not in known:
                    raise s.error("accepted_classes", f"'all' or class ids ({', '.join(sorted(known))})", name)
            classes = frozenset(names)
        x, y = s.numbers("x_range", 2, [0.30, 0.75]), s.numbers("y_range", 2, [-0.35, 0.35])
        for key, r in (("x_range", x), ("y_range", y)):
            if r[0] >= r[1]:
                raise s.error(key, "[min, max] with min < max", list(r))
        params = DetectionFilterParams(
            classes,
            (x[0], x[1]),
            (y[0], y[1]),
            s.number("max_age", 1.0, min=0.0, exclusive_min=True),
            s.number("merge_radius", 0.03, min=0.0),
        )
        s.done()
        return params


class DetectionFilter:
    def __init__(self, params: DetectionFilterParams | None = None) -> None:
        self.params = params or DetectionFilterParams()

    def __call__(self, detections: Sequence[Detection], now: float) -> list[Detection]:
        """The detections worth snapping to at time ``now``, merged; in input order."""
        p = self.params
        kept: list[Detection] = []
        for d in detections:
            x, y, _ = d.p_base
            if p.accepted_classes is not None and d.class_id not in p.accepted_classes:
                continue
            if not (p.x_range_m[0] <= x <= p.x_range_m[1] and p.y_range_m[0] <= y <= p.y_range_m[1]):
                continue
            if not (0.0 <= now - d.stamp <= p.max_age_s):
                continue
            kept.append(d)
        return _merge(kept, p.merge_radius_m)


def _merge(detections: list[Detection], radius: float) -> list[Detection]:
    """Merge same-class detections within ``radius`` of a group's centre: mean position, best
    score, newest stamp, the best-scored detection's instance id."""
    groups: list[tuple[list[Detection], list[float]]] = []  # members, running sum of x, y, z
    for d in detections:
        for members, total in groups:
            n = len(members)
            centre = (total[0] / n, total[1] / n, total[2] / n)
            if members[0].class_id == d.class_id and math.dist(centre, d.p_base) <= radius:
                members.append(d)
                total[0] += d.p_base[0]
                total[1] += d.p_base[1]
                total[2] += d.p_base[2]
                break
        else:
            groups.append(([d], list(d.p_base)))
    merged = []
    for members, total in groups:
        if len(members) == 1:
            merged.append(members[0])
            continue
        best = max(members, key=lambda d: d.score)
        n = len(members)
        centre = (total[0] / n, total[1] / n, total[2] / n)
        merged.append(Detection(best.class_id, best.instance_id, centre, best.score, max(d.stamp for d in members)))
    return merged
