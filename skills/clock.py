"""Clocks to inject: the monotonic clock for live runs, a manual one for simulated time."""

from __future__ import annotations

import time
from collections.abc import Callable

Clock = Callable[[], float]


def monotonic() -> float:
    """Seconds of the system's monotonic clock (live runs)."""
    return time.monotonic()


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
