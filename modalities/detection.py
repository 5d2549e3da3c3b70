"""Detected objects and the reference's detection filter.

A :class:`Detection` is one object instance seen by a detector, in the workplane frame (where
gestures, areas and the board are: the robot port converts to the base frame once, at the
end). The :class:`DetectionFilter` keeps those worth snapping to: accepted classes, inside
the robot's workspace bounds (given in the base frame), fresh (seen within ``max_age_s``), of
the class the detector has given that instance steadily (at least ``class_agreement`` of its sightings in the last
``class_window_s``: a frame that calls a bolt hole a bolt makes no graspable bolt), and with
same-class detections closer than ``merge_radius_m`` merged into one (a detector seeing one
bolt twice).
"""

from __future__ import annotations

import bisect
import math
import threading
from collections import Counter, deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from modalities.geometry.transform import RigidTransform
from modalities.schema import Section
from modalities.settings import Keys, Number, Numbers, Texts

Vec3 = tuple[float, float, float]
MAX_SIGHTINGS = 600  # per instance: a 30 fps detector's 20 s
MIN_SIGHTINGS = 2  # detector runs that must see an instance before it is one (a ghost is seen once)


@dataclass(frozen=True)
class Detection:
    """One detected object.

    Attributes:
        class_id: the cell's class id (``big_bolt``).
        instance_id: the object's id (``bb1``), stable while it is tracked.
        p_workplane: (x, y, z) in the workplane frame, metres.
        score: detector confidence in [0, 1].
        stamp: when it was seen, seconds (the injected clock).
        merged: the other instances the filter merged into this one (closer than
            ``merge_radius``): objects too close together to tell apart, or one seen twice.
    """

    class_id: str
    instance_id: str
    p_workplane: Vec3
    score: float
    stamp: float
    merged: tuple[str, ...] = ()


DETECTION = Keys(
    "detection", "The detection filter: which detections count as objects the robot may be sent to.",
    Texts("accepted_classes", "all", "`all`, or the class ids that may be targets", shown="`all`"),
    Numbers("x_range", (0.30, 0.75), "the robot's workspace along the base frame's x, [min, max]", "m", n=2),
    Numbers("y_range", (-0.35, 0.35), "... along its y", "m", n=2),
    Number("max_age", 1.0, "seconds since a detection was last seen before it is dropped", "s", min=0.0, max=60.0,
           exclusive_min=True),
    Number("merge_radius", 0.03, "same-class detections closer than this are one object", "m", min=0.0),
    Number("class_window", 2.0, "the sightings an instance's class is judged on", "s", min=0.0, max=60.0,
           exclusive_min=True),
    Number("class_agreement", 0.8, "the share of them that must give the detection's class", min=0.5, max=1.0,
           exclusive_min=True),
    Number("presence", 0.5, "the share of detector runs since it appeared (in that window) that saw it",
           min=0.0, max=1.0, exclusive_min=True),
)  # fmt: skip


@dataclass(frozen=True)
class DetectionFilterParams:
    """``detection:`` in the cell configuration (reference defaults in brackets)."""

    accepted_classes: frozenset[str] | None = None  # None: every class of the cell
    x_range_m: tuple[float, float] = DETECTION.default("x_range")  # base frame
    y_range_m: tuple[float, float] = DETECTION.default("y_range")
    max_age_s: float = DETECTION.default("max_age")
    merge_radius_m: float = DETECTION.default("merge_radius")
    class_window_s: float = DETECTION.default("class_window")
    class_agreement: float = DETECTION.default("class_agreement")
    presence: float = DETECTION.default("presence")

    @staticmethod
    def from_section(s: Section, known_classes: Iterable[str]) -> DetectionFilterParams:
        s.known(*DETECTION.names())
        known = set(known_classes)
        accepted = s.raw("accepted_classes", "all")
        if accepted == "all":
            classes = None
        else:
            names = DETECTION.read(s, "accepted_classes")
            for name in names:
                if name not in known:
                    raise s.error("accepted_classes", f"'all' or class ids ({', '.join(sorted(known))})", name)
            classes = frozenset(names)
        x, y = DETECTION.read(s, "x_range"), DETECTION.read(s, "y_range")
        for key, r in (("x_range", x), ("y_range", y)):
            if r[0] >= r[1]:
                raise s.error(key, "[min, max] with min < max", list(r))
        return DetectionFilterParams(
            classes,
            (x[0], x[1]),
            (y[0], y[1]),
            *(DETECTION.read(s, k) for k in ("max_age", "merge_radius", "class_window", "class_agreement",
                                             "presence")),
        )  # fmt: skip


class DetectionFilter:
    """The filter; :meth:`observe` feeds it every detector update (the class votes), the call
    filters the latest one (thread-safe: a detector thread observes, the tree calls)."""

    def __init__(self, params: DetectionFilterParams | None = None,
                 base_from_workplane: RigidTransform | None = None) -> None:  # fmt: skip
        """``base_from_workplane``: the robot's mount, where the workspace bounds are checked
        (None: the two frames coincide)."""
        self.params = params or DetectionFilterParams()
        self.base_from_workplane = base_from_workplane or RigidTransform.identity()
        # the bounds are checked on every detection at every tick: the transform's rows as plain numbers
        mount = self.base_from_workplane
        self._rows = [(*row, t) for row, t in zip(mount.rotation.tolist(), mount.translation.tolist(), strict=True)]
        self._sightings: dict[str, deque[tuple[float, str]]] = {}  # instance id -> (stamp, class)
        self._counts: dict[str, Counter[str]] = {}  # instance id -> class -> sightings in the window
        self._runs: deque[float] = deque(maxlen=MAX_SIGHTINGS)  # the detector runs' stamps in the window
        self._lock = threading.Lock()

    def observe(self, detections: Sequence[Detection], stamp: float | None = None) -> None:
        """One detector run on the frame of ``stamp`` (None: its detections' newest; a run
        that saw nothing then counts for nothing): each instance's class is counted;
        sightings and runs older than ``class_window_s`` are forgotten."""
        if stamp is None and not detections:
            return
        newest = max((d.stamp for d in detections), default=stamp)
        assert newest is not None
        run = newest if stamp is None else max(stamp, newest)
        horizon = run - self.params.class_window_s
        with self._lock:
            self._runs.append(run)
            while self._runs and self._runs[0] < horizon:
                self._runs.popleft()
            for d in detections:
                seen = self._sightings.setdefault(d.instance_id, deque())
                counts = self._counts.setdefault(d.instance_id, Counter())
                if len(seen) >= MAX_SIGHTINGS:
                    counts[seen.popleft()[1]] -= 1
                seen.append((d.stamp, d.class_id))
                counts[d.class_id] += 1
            for instance in list(self._sightings):
                seen, counts = self._sightings[instance], self._counts[instance]
                while seen and seen[0][0] < horizon:
                    counts[seen.popleft()[1]] -= 1
                if not seen:
                    del self._sightings[instance], self._counts[instance]

    def agreement(self, d: Detection) -> float:
        """The share of the instance's recent sightings that gave ``d``'s class (1 when the
        filter has not observed it)."""
        with self._lock:
            return self._agreement(d)

    def _agreement(self, d: Detection) -> float:  # the lock held
        seen = self._sightings.get(d.instance_id)
        if not seen:
            return 1.0
        return self._counts[d.instance_id][d.class_id] / len(seen)

    def presence(self, d: Detection) -> tuple[int, int] | None:
        """(the detector runs that saw ``d``'s instance, the runs since it first did), both
        within ``class_window_s``; None when the filter has not observed it, or has observed
        fewer than ``MIN_SIGHTINGS`` runs in all (a cell just started: what it sees is there)."""
        with self._lock:
            return self._presence(d)

    def _presence(self, d: Detection) -> tuple[int, int] | None:  # the lock held
        seen = self._sightings.get(d.instance_id)
        if not seen or len(self._runs) < MIN_SIGHTINGS:
            return None
        since = len(self._runs) - bisect.bisect_left(self._runs, seen[0][0])
        return len(seen), max(since, len(seen))

    def __call__(self, detections: Sequence[Detection], now: float) -> list[Detection]:
        """The detections worth snapping to at time ``now``, merged; in input order."""
        with self._lock:  # once for them all
            kept = [d for d in detections if self._dropped_because(d, now) is None]
        return _merge(kept, self.params.merge_radius_m)

    def dropped_because(self, d: Detection, now: float) -> str | None:
        """Why ``d`` is no detection worth snapping to at ``now`` (None: it is one)."""
        with self._lock:
            return self._dropped_because(d, now)

    def _dropped_because(self, d: Detection, now: float) -> str | None:  # the lock held
        p = self.params
        if self._agreement(d) < p.class_agreement:
            return "changes class from frame to frame"
        presence = self._presence(d)
        if presence is not None and (presence[0] < MIN_SIGHTINGS or presence[0] < presence[1] * p.presence):
            return f"was seen in {presence[0]} of the last {presence[1]} detector runs: not yet an object"
        px, py, pz = d.p_workplane
        (a0, a1, a2, at), (b0, b1, b2, bt) = self._rows[0], self._rows[1]
        x, y = a0 * px + a1 * py + a2 * pz + at, b0 * px + b1 * py + b2 * pz + bt  # base frame
        if p.accepted_classes is not None and d.class_id not in p.accepted_classes:
            return "is not of detection.accepted_classes"
        if not (p.x_range_m[0] <= x <= p.x_range_m[1] and p.y_range_m[0] <= y <= p.y_range_m[1]):
            return "lies outside detection.x_range and y_range"
        if now - d.stamp > p.max_age_s:
            return (
                f"was seen {now - d.stamp:.1f} s ago, more than detection.max_age ({p.max_age_s:g} s): frames are late"
            )
        if now < d.stamp:
            return f"is stamped {d.stamp - now:.1f} s ahead: the camera's clock is not the cell's"
        return None

    def why_none(self, detections: Sequence[Detection], now: float) -> str | None:
        """When ``detections`` hold objects and none is worth snapping to at ``now``: why
        (for the newest one), else None."""
        if not detections:
            return None
        newest = max(detections, key=lambda d: d.stamp)
        why = self.dropped_because(newest, now)
        return None if why is None else f"{newest.instance_id} ({newest.class_id.replace('_', ' ')}) {why}"


def _merge(detections: list[Detection], radius: float) -> list[Detection]:
    """Merge same-class detections within ``radius`` of a group's centre: mean position, best
    score, newest stamp, the best-scored detection's instance id."""
    groups: list[tuple[list[Detection], list[float]]] = []  # members, running sum of x, y, z
    for d in detections:
        for members, total in groups:
            if members[0].class_id != d.class_id:
                continue
            n = len(members)
            centre = (total[0] / n, total[1] / n, total[2] / n)
            if math.dist(centre, d.p_workplane) <= radius:
                members.append(d)
                total[0] += d.p_workplane[0]
                total[1] += d.p_workplane[1]
                total[2] += d.p_workplane[2]
                break
        else:
            groups.append(([d], list(d.p_workplane)))
    merged = []
    for members, total in groups:
        if len(members) == 1:
            merged.append(members[0])
            continue
        best = max(members, key=lambda d: d.score)
        n = len(members)
        centre = (total[0] / n, total[1] / n, total[2] / n)
        others = tuple(sorted({d.instance_id for d in members} - {best.instance_id}))
        merged.append(Detection(best.class_id, best.instance_id, centre, best.score, max(d.stamp for d in members),
                                others))  # fmt: skip
    return merged
