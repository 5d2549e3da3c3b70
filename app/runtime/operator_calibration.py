"""The pointing calibration dialogue: the cell asks the operator to point at each calibration
spot with each arm, collects the held gestures, and fits the operator's correction.

It runs tick by tick on the injected clock over the snap inputs that the one perception
pipeline fills (a live camera, or the simulated cell), and speaks through the cell's
speaker. Per arm and spot it asks for ``HELD_PER_SPOT`` careful gestures ("point at target 3
with your right hand and hold it") and ``QUICK_PER_SPOT`` quick ones ("now as you would at
work"); a gesture is taken once ``HELD_POINTS`` gesture points of that arm hold still (the
snap's stability test); between two, the arm must come down. A spot that gets no held
gesture within ``timeout_s`` is skipped and said.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from modalities.pointing_calibration import (
    HELD_PER_SPOT,
    QUICK_PER_SPOT,
    SPOTS,
    ArmGestures,
    OperatorCalibration,
    fit_operator,
)
from skills.clock import Clock
from skills.events import EventLog
from skills.snap.inputs import SnapInputs
from skills.snap.params import SnapParams
from skills.snap.strategy import GestureWindow
from skills.speaker import Speaker

HELD_POINTS = 15  # gesture points of one held gesture (the paper's N)
REST_S = 0.5  # no point of the arm for this long: it came down


@dataclass(frozen=True)
class Ask:
    """One gesture asked for: the arm, the spot's number and place, held carefully or quick."""

    arm: str
    spot: int
    at: tuple[float, float]
    careful: bool


@dataclass
class CalibrationDialogue:
    """Asks for every gesture of :func:`plan` in turn; :meth:`step` once per tick, until it
    returns True; then :meth:`fit`.

    Blackboard: none (this is not part of the decision layer). Events: ``calibration`` with
    ``asked`` (arm, spot, careful), ``took`` (its mean) or ``skipped``.
    """

    inputs: SnapInputs
    speaker: Speaker
    clock: Clock
    events: EventLog
    hands: list[str]
    radius_m: float = 0.05
    timeout_s: float = 20.0
    asks: list[Ask] = field(init=False)
    collected: dict[str, ArmGestures] = field(init=False)
    _k: int = field(default=0, init=False)
    _state: str = field(default="ask", init=False)
    _since: float = field(default=0.0, init=False)
    _window: GestureWindow | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        self.asks = plan(self.hands)
        self.collected = {arm: ArmGestures() for arm in self.hands}

    @property
    def current(self) -> Ask | None:
        """The gesture being asked for, None once every one was."""
        return self.asks[self._k] if self._k < len(self.asks) else None

    @property
    def asked(self) -> int:
        """How many gestures were asked for so far (the current one included)."""
        return min(self._k + 1, len(self.asks))

    def step(self) -> bool:
        """Advance the dialogue by one tick (never blocks); True once every gesture was asked."""
        now, ask = self.clock(), self.current
        if ask is None:
            return True
        if self._state == "ask":
            self.speaker.say(prompt(ask))
            self.events.record("calibration", asked={"arm": ask.arm, "spot": ask.spot, "careful": ask.careful})
            params = dataclasses.replace(SnapParams(), samples=HELD_POINTS, radius_m=self.radius_m, arm=ask.arm)
            self._window = GestureWindow(params)
            self._window.reset(now)
            self._state, self._since = "collect", now
        elif self._state == "collect":
            assert self._window is not None
            held = self._window.update(self.inputs)
            if held is not None:
                xy = np.array(held.samples)
                self.collected[ask.arm].add(ask.at, held.mean, float(xy.std(axis=0).mean()), ask.careful)
                self.events.record("calibration", took={"arm": ask.arm, "spot": ask.spot, "mean": list(held.mean)})
                self.speaker.say("Thank you. Lower your arm.")
                self._state, self._since = "rest", now
            elif now - self._since >= self.timeout_s:
                self.speaker.say("I did not see you hold it. Next one.")
                self.events.record("calibration", skipped={"arm": ask.arm, "spot": ask.spot})
                self._state, self._since = "rest", now
        elif self._state == "rest":
            latest = [p.stamp for p in self.inputs.latest_gestures() if p.arm == ask.arm]
            if not latest or now - max(latest) >= REST_S or now - self._since >= self.timeout_s:
                self._k += 1
                self._state = "ask"
        return self.current is None

    def fit(self, name: str) -> OperatorCalibration:
        """The operator's calibration from what was collected.

        Raises:
            ValueError: an arm with held gestures at fewer than 3 spots.
        """
        usable = {arm: _without_empty(g) for arm, g in self.collected.items()}
        return fit_operator(name, usable)


def _without_empty(g: ArmGestures) -> ArmGestures:
    """Only the spots with a held gesture (a skipped spot is left out, not guessed)."""
    keep = [k for k, m in enumerate(g.means) if m]
    return ArmGestures([g.spots[k] for k in keep], [g.means[k] for k in keep], [g.quick[k] for k in keep],
                       list(g.point_sd_m))  # fmt: skip


def plan(hands: list[str]) -> list[Ask]:
    """Every gesture a calibration asks for: per arm, per spot, the careful ones, then the quick."""
    return [Ask(arm, k + 1, spot, careful) for arm in hands for k, spot in enumerate(SPOTS)
            for careful in [True] * HELD_PER_SPOT + [False] * QUICK_PER_SPOT]  # fmt: skip


def prompt(ask: Ask) -> str:
    if ask.careful:
        return f"With your {ask.arm} hand, point at target {ask.spot} and hold it."
    return f"Now point at target {ask.spot} with your {ask.arm} hand as you would at work."
