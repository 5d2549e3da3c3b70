"""What the cell learns about how its operator points, from the gestures whose target turned
out to be known: a pick (or a give it fetched) that the operator let finish, after a question
they answered or without one.

Each such gesture is a label: where the gesture mean fell (workplane x, y, metres, after any
calibration) and the centre of the object picked. Per arm, from the last ``WINDOW`` labels:

- the **offset** (what to add to a gesture mean to land on the spot meant): the labels' mean
  error shrunk towards none by ``OFFSET_PRIOR`` pseudo-labels, at most ``MAX_OFFSET_M`` long;
- the **spread** (per axis, of one gesture's mean about the spot meant, once the offset is
  taken out): the prior spread counted as ``SPREAD_PRIOR`` pseudo-labels pooled with the
  labels' scatter, kept within [``MIN_SPREAD_M``, ``MAX_SPREAD_M``].

So the estimate starts as the cell's (or the calibration's) prior, moves with the evidence,
never past its bounds, and forgets what is older than the window: a label that was wrong (a
pick the operator meant otherwise and did not stop) weighs one ``WINDOW``-th and leaves with
time. :meth:`OperatorLearning.forget` goes back to the prior at once; nothing is written
anywhere unless asked for (:meth:`OperatorLearning.calibration`, saved by ``run
--save-operator FILE``).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping
from typing import NamedTuple

from modalities.pointing_calibration import ArmCorrection, OperatorCalibration, PointingModel

XY = tuple[float, float]
WINDOW = 20  # labels kept per arm: the newest
OFFSET_PRIOR = 2.0  # pseudo-labels of no offset
SPREAD_PRIOR = 3.0  # pseudo-labels at the prior spread
MAX_OFFSET_M = 0.08  # the paper's worst hand missed by 6.7 cm
MIN_SPREAD_M = 0.012  # never surer than this: the detector's and the refinery's own error
MAX_SPREAD_M = 0.10


class Label(NamedTuple):
    """One gesture whose target is known: where its mean fell and the spot meant (workplane
    x, y, metres)."""

    gestured: XY
    meant: XY


class OperatorLearning:
    """The operator's offset and spread per arm, learned from labelled gestures (see the
    module). ``prior(arm)`` is the spread before any label (the calibration's, else the
    cell's ``uncalibrated`` for that arm).

    Args:
        prior: the arm's spread before any label.
        window: labels kept per arm.
    """

    def __init__(self, prior: Callable[[str], PointingModel], window: int = WINDOW) -> None:
        if window < 1:
            raise ValueError(f"window must be at least 1, got {window}")
        self.prior = prior
        self.window = window
        self._labels: dict[str, deque[Label]] = {}

    def learn(self, arm: str, gestured: XY, meant: XY) -> None:
        """One labelled gesture of ``arm``. A label further off than ``MAX_SPREAD_M`` plus
        ``MAX_OFFSET_M`` is not the operator's error but a selection that was not meant: it
        is left out."""
        if not all(math.isfinite(v) for v in (*gestured, *meant)):
            raise ValueError(f"a label needs finite points, got {gestured!r} -> {meant!r}")
        if math.dist(gestured, meant) > MAX_OFFSET_M + 2 * MAX_SPREAD_M:
            return
        self._labels.setdefault(arm, deque(maxlen=self.window)).append(Label(gestured, meant))

    def labels(self, arm: str) -> tuple[Label, ...]:
        return tuple(self._labels.get(arm, ()))

    def forget(self) -> None:
        """Back to the prior: every label dropped."""
        self._labels.clear()

    def offset(self, arm: str) -> XY:
        """What to add to a gesture mean of ``arm`` (metres)."""
        labels = self._labels.get(arm)
        if not labels:
            return 0.0, 0.0
        n = len(labels) + OFFSET_PRIOR
        dx = sum(m[0] - g[0] for g, m in labels) / n
        dy = sum(m[1] - g[1] for g, m in labels) / n
        length = math.hypot(dx, dy)
        if length > MAX_OFFSET_M:
            dx, dy = dx * MAX_OFFSET_M / length, dy * MAX_OFFSET_M / length
        return dx, dy

    def corrected(self, arm: str, gestured: XY) -> XY:
        dx, dy = self.offset(arm)
        return gestured[0] + dx, gestured[1] + dy

    def pointing(self, arm: str) -> PointingModel:
        """The arm's spread now: the prior's until a label comes."""
        prior = self.prior(arm)
        labels = self._labels.get(arm)
        if not labels:
            return prior
        dx, dy = self.offset(arm)
        scatter = sum((m[0] - g[0] - dx) ** 2 + (m[1] - g[1] - dy) ** 2 for g, m in labels) / 2  # per axis
        variance = (SPREAD_PRIOR * prior.gesture_sd_m**2 + scatter) / (SPREAD_PRIOR + len(labels))
        sd = min(MAX_SPREAD_M, max(MIN_SPREAD_M, math.sqrt(variance)))
        return PointingModel(sd, prior.sample_sd_m)

    def calibration(self, name: str, start: OperatorCalibration | None = None) -> OperatorCalibration:
        """What was learned as an operator file's calibration: per arm with labels, the
        correction it started from (``start``'s, else none) shifted by the learned offset,
        with the learned spread; the other arms as they were."""
        arms: dict[str, ArmCorrection] = dict(start.arms) if start is not None else {}
        for arm, labels in self._labels.items():
            if not labels:
                continue
            before = arms.get(arm)
            matrix = before.matrix if before is not None else ((1.0, 0.0), (0.0, 1.0))
            was = before.offset if before is not None else (0.0, 0.0)
            dx, dy = self.offset(arm)
            model = before.model if before is not None and before.model == "affine" else "offset"
            arms[arm] = ArmCorrection(model, matrix, (was[0] + dx, was[1] + dy), self.pointing(arm))
        return OperatorCalibration(name, _ordered(arms))


def _ordered(arms: Mapping[str, ArmCorrection]) -> dict[str, ArmCorrection]:
    return {arm: arms[arm] for arm in ("right", "left") if arm in arms}
