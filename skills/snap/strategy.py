"""The abstract :class:`SnapStrategy` and what strategies share: the cell's catalogue and a
window of gesture samples with the paper's stability test."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

from modalities.cell import ObjectClass, ObjectGroup, PlaceArea, classes_of
from modalities.pointing_calibration import OperatorCalibration, PointingModel
from modalities.refinery import ARMS
from skills.snap.goal import SnapFailure, SnapFeedback, SnapGoal, SnapResult
from skills.snap.inputs import SnapInputs
from skills.snap.learning import OperatorLearning
from skills.snap.params import SnapParams

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class SnapContext:
    """What every strategy of a cell reads: its inputs, settings and catalogue. Everything a
    strategy reads and answers is in the workplane frame (gestures, detections, areas).

    Attributes:
        areas: the place areas (the cell's, or a scenario's world).
        board_area_m2: the board's area (a posterior's "pointing at nothing").
        calibration: the operator's, for their spread per arm (the correction itself is
            applied where gestures enter, :class:`~skills.perception.PerceptionPipeline`).
        dominant_arm: the operator's (``operator.handedness``): which uncalibrated spread.
        learning: what the cell learns of the operator's pointing (None: ``snap.learn`` is
            off): it shifts gesture means (:meth:`corrected`) and sets the spread.
    """

    inputs: SnapInputs
    params: SnapParams
    classes: Mapping[str, ObjectClass]
    groups: Mapping[str, ObjectGroup]
    areas: Mapping[str, PlaceArea]
    board_area_m2: float = 0.48
    calibration: OperatorCalibration | None = None
    dominant_arm: str = "right"
    learning: OperatorLearning | None = None

    def pointing(self, arm: str) -> PointingModel:
        """The operator's spread with ``arm``: as learned, else :func:`prior_pointing`."""
        if self.learning is not None:
            return self.learning.pointing(arm)
        return prior_pointing(self.params, self.calibration, self.dominant_arm, arm)

    def corrected(self, arm: str, mean: tuple[float, float]) -> tuple[float, float]:
        """A gesture mean of ``arm`` with the learned offset added (as it is, learning off)."""
        return mean if self.learning is None else self.learning.corrected(arm, mean)

    def classes_of(self, group: str) -> frozenset[str]:
        """Class ids a goal's group means: the class itself, or a group's classes."""
        return classes_of(self.classes, group)

    def spoken(self, group: str) -> str:
        """How the cell says a class or group ("big bolt")."""
        named = self.classes.get(group) or self.groups.get(group)
        return named.names[0] if named is not None else group.replace("_", " ")


def prior_pointing(params: SnapParams, calibration: OperatorCalibration | None, dominant_arm: str,
                   arm: str) -> PointingModel:  # fmt: skip
    """The operator's spread with ``arm`` before the cell has learned anything: calibrated,
    else the cell's ``uncalibrated`` for their dominant or their other arm."""
    calibrated = calibration.pointing(arm) if calibration is not None else None
    if calibrated is not None:
        return calibrated
    return params.pointing if arm == dominant_arm else params.other_arm_pointing


class SnapStrategy(ABC):
    """One way of locking onto a target (the reference's ``SnapStrategy``).

    ``reset`` starts a goal at time ``now``; ``step`` is called once per tick and returns a
    result, a failure, or None for "not yet" (never blocks); ``feedback`` says how it goes.
    """

    name: str = "strategy"

    def __init__(self, context: SnapContext) -> None:
        self.context = context
        self.goal: SnapGoal | None = None
        self.feedback = SnapFeedback("idle")

    @abstractmethod
    def reset(self, goal: SnapGoal, now: float) -> None: ...

    @abstractmethod
    def step(self, now: float) -> SnapResult | SnapFailure | None: ...


@dataclass(frozen=True)
class StableGesture:
    """A stable selection: the person and arm, the mean of its samples (workplane x, y), the
    samples."""

    person_id: int
    arm: str
    mean: tuple[float, float]
    samples: tuple[tuple[float, float], ...]


class GestureWindow:
    """The last N gesture points per (person, arm) since a goal started, and the paper's
    stability test: every sample within ``radius`` of their mean. The window slides, so an
    operator who moves on to a new spot is followed. Only the operator's points arrive (see
    :class:`~skills.snap.inputs.SnapInputs`); keyed by person too, the points of a new
    operator never mix with the last one's."""

    def __init__(self, params: SnapParams) -> None:
        self.params = params
        self.arms = ARMS if params.arm == "both" else (params.arm,)
        self._samples: dict[tuple[int, str], deque[tuple[float, float]]] = {}
        self._cursor = -math.inf
        self.spread_m: float | None = None

    def reset(self, now: float) -> None:
        self._samples = {}
        self._cursor = now
        self.spread_m = None

    def update(
        self, inputs: SnapInputs, needed: int | None = None, still_m: float | None = None
    ) -> StableGesture | None:
        """Take the new gesture points; of the windows holding ``needed`` points or more
        (default: ``samples``), the stable one with the least spread, or None. With
        ``still_m``, a window is stable only if its two halves' means are that close too (an
        arm still moving, however slowly, is not held)."""
        needed = self.params.samples if needed is None else needed
        for point in inputs.gestures_since(self._cursor, self.arms):
            key = (point.person_id, point.arm)
            if key not in self._samples:
                self._samples[key] = deque(maxlen=self.params.samples)
            self._samples[key].append(point.xy)
            self._cursor = max(self._cursor, point.stamp)
        best: StableGesture | None = None
        self.spread_m = None
        for (person, arm), window in self._samples.items():
            if len(window) < needed:
                continue
            n = len(window)
            mean = (sum(p[0] for p in window) / n, sum(p[1] for p in window) / n)
            spread = max(math.dist(p, mean) for p in window)
            if still_m is not None and _drift(window) > still_m:
                spread = max(spread, self.params.radius_m + _drift(window))  # moving: not held
            if self.spread_m is None or spread < self.spread_m:
                self.spread_m = spread
                if spread <= self.params.radius_m:
                    best = StableGesture(person, arm, mean, tuple(window))
        return best

    @property
    def collected(self) -> int:
        return max((len(w) for w in self._samples.values()), default=0)

    def feedback(self, text: str | None = None) -> SnapFeedback:
        needed = self.params.samples
        if text is None:
            if self.collected < needed:
                text = f"Collecting gesture samples ({self.collected}/{needed})."
            else:
                text = f"Hold still: the samples spread {100 * (self.spread_m or 0):.1f} cm."
        return SnapFeedback(text, self.collected, needed, self.spread_m)


def _drift(window: deque[tuple[float, float]]) -> float:
    """How far the mean of a window's newer half is from its older half's, metres."""
    points = list(window)
    half = len(points) // 2
    old, new = points[:half], points[len(points) - half :]
    if not old:
        return 0.0
    mo = (sum(p[0] for p in old) / half, sum(p[1] for p in old) / half)
    mn = (sum(p[0] for p in new) / half, sum(p[1] for p in new) / half)
    return math.dist(mo, mn)
