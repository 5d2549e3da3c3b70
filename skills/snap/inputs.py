"""The input streams every snap server reads: gesture points, detections and utterances.

One writer (the perception pipeline, or a ROS callback) adds to them; any number of
strategies read them, each keeping its own cursor (a stamp). A lock makes the ROS callbacks
safe; everything is stamped on the injected clock.

Gesture points of every tracked person are kept, keyed by (person, arm); the perception
pipeline's operator policy says which person is the operator (:meth:`SnapInputs.set_operator`),
and strategies read only the operator's points: a bystander never selects anything.
``taps`` see every write (a session recording): ``("gesture", point)``, ``("operator",
person_id)`` on a change, ``("detections", (list, stamp))`` with the stamp as given.

:class:`InputWriter` is the writing side alone: what a perception pipeline or a ROS callback
is handed (the inputs themselves, or a live cell's gate in front of them).
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Protocol

from modalities.detection import Detection, DetectionFilter
from modalities.refinery import GesturePoint
from modalities.speech import HeardUtterances

MISSES_TO_FORGET = 3  # detector runs in a row that do not see an object ...
CONTRADICTED_AFTER_S = 1.0  # ... over at least this long (the reference's max_age): it is gone


class InputWriter(Protocol):
    """Where gesture points, the operator and detector runs are written."""

    def add_gesture(self, point: GesturePoint) -> None: ...

    def set_operator(self, person_id: int | None) -> None: ...

    def set_detections(self, detections: Sequence[Detection], stamp: float | None = None) -> None: ...


class SnapInputs:
    """Recent gesture points (per person and arm), the operator, the recent detections (each
    instance's newest), and what was heard (``utterances``: the one store of it, which the
    decision layer consumes and the speech strategies read).

    Args:
        detection_filter: applied when strategies read the detections (freshness needs ``now``).
        history_s: how long gesture points and utterances are kept.
    """

    def __init__(self, detection_filter: DetectionFilter | None = None, history_s: float = 10.0) -> None:
        self.detection_filter = detection_filter or DetectionFilter()
        self.history_s = history_s
        self._lock = threading.Lock()
        self._gestures: deque[GesturePoint] = deque()
        self._operator: int | None = None
        self._detections: dict[str, Detection] = {}  # instance id -> its newest detection
        self._misses: dict[str, int] = {}  # instance id -> detector runs in a row that did not see it
        self._last_run = -math.inf  # the newest detector run's frame stamp
        self._version = 0  # bumped by set_detections; with `now`, keys the filtered cache
        self._filtered: tuple[float, int, list[Detection]] | None = None
        self.utterances = HeardUtterances(history_s)
        self.taps: list[Callable[[str, Any], None]] = []  # see every write: ("gesture", point) ...

    def _tap(self, kind: str, value: Any) -> None:
        for tap in self.taps:
            tap(kind, value)

    def add_gesture(self, point: GesturePoint) -> None:
        with self._lock:
            self._gestures.append(point)
            while self._gestures and point.stamp - self._gestures[0].stamp > self.history_s:
                self._gestures.popleft()
        self._tap("gesture", point)

    def set_operator(self, person_id: int | None) -> None:
        """The person track whose gestures select (None: nobody's do)."""
        with self._lock:
            changed, self._operator = person_id != self._operator, person_id
        if changed:
            self._tap("operator", person_id)

    @property
    def operator(self) -> int | None:
        with self._lock:
            return self._operator

    def set_detections(self, detections: Sequence[Detection], stamp: float | None = None) -> None:
        """One detector run's list (empty: it saw nothing) on the frame of ``stamp`` (None:
        its detections' newest stamp): each instance's newest detection is kept until it is
        contradicted (the runs of ``CONTRADICTED_AFTER_S`` since it was last seen, at least
        ``MISSES_TO_FORGET`` of them, all missed it: an object the arm hides for a moment is
        still there, one taken away is gone) or the filter's ``max_age_s`` has passed (late
        frames do not empty the table); their classes are counted."""
        self.detection_filter.observe(detections, stamp)
        given = stamp
        with self._lock:
            if stamp is None:
                stamp = max((d.stamp for d in detections), default=self._last_run)
            self._last_run = max(self._last_run, stamp)
            seen = {d.instance_id for d in detections}
            for d in detections:
                self._detections[d.instance_id] = d
                self._misses.pop(d.instance_id, None)
            for i in [i for i in self._detections if i not in seen]:
                self._misses[i] = self._misses.get(i, 0) + 1
                if self._misses[i] >= MISSES_TO_FORGET and \
                        self._last_run - self._detections[i].stamp >= CONTRADICTED_AFTER_S:  # fmt: skip
                    del self._detections[i], self._misses[i]
            if detections:
                horizon = max(d.stamp for d in detections) - self.detection_filter.params.max_age_s
                for i in [i for i, d in self._detections.items() if d.stamp < horizon]:
                    del self._detections[i]
                    self._misses.pop(i, None)
            self._version += 1
        self._tap("detections", (list(detections), given))

    def gestures_since(self, stamp: float, arms: Iterable[str]) -> list[GesturePoint]:
        """The operator's gesture points of ``arms`` newer than ``stamp``, oldest first."""
        wanted = set(arms)
        newer: list[GesturePoint] = []
        with self._lock:
            operator = self._operator
            for p in reversed(self._gestures):  # in stamp order: stop at the first old one
                if p.stamp <= stamp:
                    break
                if p.arm in wanted and p.person_id == operator:
                    newer.append(p)
        newer.reverse()
        return newer

    def latest_gestures(self, since: float = -math.inf, everyone: bool = False) -> list[GesturePoint]:
        """The newest gesture point of each of the operator's arms (of every person's with
        ``everyone``) stamped at or after ``since``."""
        latest: dict[tuple[int, str], GesturePoint] = {}
        with self._lock:
            operator = self._operator
            for p in reversed(self._gestures):  # newest first: stop at the first old one
                if p.stamp < since:
                    break
                if everyone or p.person_id == operator:
                    latest.setdefault((p.person_id, p.arm), p)
        return list(latest.values())

    def detections(self, now: float) -> list[Detection]:
        """The filtered detections at time ``now`` (filtered once per time and detector update,
        however many servers and behaviours ask in a tick)."""
        with self._lock:
            raw, version, cached = list(self._detections.values()), self._version, self._filtered
        if cached is not None and cached[0] == now and cached[1] == version:
            return list(cached[2])
        filtered = self.detection_filter(raw, now)
        with self._lock:
            self._filtered = (now, version, filtered)
        return list(filtered)

    def obstacles(self, now: float) -> list[Detection]:
        """Everything detected and not yet contradicted nor older than ``max_age_s`` at
        ``now``, unfiltered: an object whose class flickers, of a class not accepted, or
        outside the robot's bounds is no target, but still lies where an object must not be
        put down."""
        max_age = self.detection_filter.params.max_age_s
        with self._lock:
            return [d for d in self._detections.values() if now - d.stamp <= max_age]

    def why_none(self, now: float) -> str | None:
        """When objects were detected and none of them is worth snapping to at ``now``: why
        (the newest one's reason: too old, outside the bounds...), else None."""
        with self._lock:
            raw = list(self._detections.values())
        return self.detection_filter.why_none(raw, now)
