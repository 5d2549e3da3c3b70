"""Clocks to inject: any ``() -> seconds`` callable (``time.monotonic`` for live runs), and
a manual one for simulated time."""

from __future__ import annotations

from collections.abc import Callable

Clock = Callable[[], float]


class ManualClock:
    """Simulated time: it stands still until advanced. Call it for the time."""

    def __init__(self, start: float = 0.0) -> None:
        self.now = start

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> float:
        if seconds < 0:
            raise ValueError(f"time only moves forward, got {seconds}")
        self.now += seconds
        return self.now
