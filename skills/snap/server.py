"""`SnapServer`: one strategy serving one goal at a time, polled on the injected clock.

The in-process counterpart of the reference's ``SnapActionNode`` (an actionlib server): send a
goal, poll it every tick (feedback while collecting, then succeeded, aborted or cancelled),
cancel it at any time. No thread and no sleep: the caller's tick drives it, so a cancel takes
effect at once and a scenario runs on simulated time.
"""

from __future__ import annotations

from enum import Enum
from typing import Protocol

from skills.clock import Clock
from skills.snap.goal import SnapFailure, SnapFeedback, SnapGoal, SnapResult
from skills.snap.strategy import SnapStrategy


class SnapStatus(Enum):
    IDLE = "idle"
    ACTIVE = "active"
    SUCCEEDED = "succeeded"
    ABORTED = "aborted"
    CANCELLED = "cancelled"


class SnapServerPort(Protocol):
    """What the decision layer needs of a snap server (in-process here, actionlib in ROS)."""

    name: str
    status: SnapStatus

    def send(self, goal: SnapGoal) -> None: ...
    def poll(self) -> SnapStatus: ...
    def cancel(self) -> None: ...
    @property
    def result(self) -> SnapResult | None: ...
    @property
    def failure(self) -> SnapFailure | None: ...
    @property
    def feedback(self) -> SnapFeedback: ...


class SnapServer:
    """Runs ``strategy`` for one goal at a time.

    Args:
        name: the server's name (``gesture_object``...).
        strategy: how it locks onto a target.
        clock: the injected clock, seconds.
        default_timeout_s: for goals without their own timeout.
    """

    def __init__(self, name: str, strategy: SnapStrategy, clock: Clock, default_timeout_s: float = 20.0) -> None:
        self.name = name
        self.strategy = strategy
        self.clock = clock
        self.default_timeout_s = default_timeout_s
        self.status = SnapStatus.IDLE
        self.goal: SnapGoal | None = None
        self._result: SnapResult | None = None
        self._failure: SnapFailure | None = None
        self._started = 0.0

    @property
    def result(self) -> SnapResult | None:
        return self._result

    @property
    def failure(self) -> SnapFailure | None:
        return self._failure

    @property
    def feedback(self) -> SnapFeedback:
        return self.strategy.feedback

    def send(self, goal: SnapGoal) -> None:
        """Start ``goal``, replacing any goal still active."""
        self.goal = goal
        self._result = None
        self._failure = None
        self._started = self.clock()
        self.strategy.reset(goal, self._started)
        self.status = SnapStatus.ACTIVE

    def poll(self) -> SnapStatus:
        """Advance the active goal by one step and return its status."""
        if self.status is not SnapStatus.ACTIVE:
            return self.status
        assert self.goal is not None
        now = self.clock()
        outcome = self.strategy.step(now)
        if isinstance(outcome, SnapResult):
            self._result = outcome
            self.status = SnapStatus.SUCCEEDED
        elif isinstance(outcome, SnapFailure):
            self._failure = outcome
            self.status = SnapStatus.ABORTED
        else:
            timeout = self.goal.timeout_s if self.goal.timeout_s is not None else self.default_timeout_s
            if now - self._started >= timeout:
                self._failure = SnapFailure(f"no selection within {timeout:g} seconds")
                self.status = SnapStatus.ABORTED
        return self.status

    def cancel(self) -> None:
        """Cancel the active goal; the server is free at once."""
        if self.status is SnapStatus.ACTIVE:
            self.status = SnapStatus.CANCELLED
