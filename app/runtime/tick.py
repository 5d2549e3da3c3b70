"""The tick loop of a live run: the tree at the cell's rate on the monotonic clock, with the
inputs that came from other threads let in before each tick and one time for the whole tick."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import py_trees

from skills.clock import Clock

TICK_TIME_DIGITS = 4  # a tick's time, to 0.1 ms: what the recording keeps, so a replay ticks at it exactly


class TickClock:
    """The decision layer's clock on a live cell: inside :meth:`tick`, on the ticking thread,
    the tick's time (read once, to ``TICK_TIME_DIGITS``); anywhere else ``source``'s time.

    Every behaviour, snap server, robot call and event of one tick sees one time, the time
    the recording writes for the tick, so a replay that ticks at that time sees what the live
    tick saw (on a busy machine one tick takes tens of milliseconds: a timeout read early and
    late in it could go both ways). It is the time at the tick's start rounded up, never
    before an input let in just before it. A camera's or recogniser's thread reading it while
    a tick runs gets the time now, as its stamps need.

    Args:
        source: seconds, monotonic (the session's clock).
    """

    def __init__(self, source: Clock) -> None:
        self.source = source
        self._frozen: float | None = None
        self._ticker: int | None = None

    def __call__(self) -> float:
        frozen = self._frozen
        if frozen is not None and threading.get_ident() == self._ticker:
            return frozen
        return self.source()

    @contextmanager
    def tick(self) -> Iterator[float]:
        """Holds the clock at the tick's time (yielded) on this thread until the block ends."""
        scale = 10**TICK_TIME_DIGITS
        self._ticker, self._frozen = threading.get_ident(), math.ceil(self.source() * scale) / scale
        try:
            yield self._frozen
        finally:
            self._frozen = self._ticker = None


class TickLoop:
    """Ticks ``tree`` (``BehaviourTree.tick()``, so its post-tick handlers run) at ``tick_hz``
    until told to stop.

    Args:
        poll: called on every pass of the loop (about 100 Hz): the speaker's queue.
        step: called at ``step_hz``: a simulated cell's camera frames.
        admit: called just before each tick: lets in the inputs that other threads made
            (:class:`~app.runtime.gate.InputGate`), so that a tick sees each whole or not at all.
        clock: held at the tick's time while the tree ticks (:class:`TickClock`).
    """

    def __init__(self, tree: py_trees.trees.BehaviourTree, tick_hz: float, poll: Callable[[], None],
                 step: Callable[[], None] | None = None, step_hz: float = 30.0,
                 admit: Callable[[], object] | None = None, clock: TickClock | None = None) -> None:  # fmt: skip
        self.tree, self.period, self.poll = tree, 1.0 / tick_hz, poll
        self.step, self.step_period = step, 1.0 / step_hz
        self.admit, self.clock = admit, clock
        self.stopping = threading.Event()

    def tick(self) -> None:
        """One tick: the waiting inputs let in, then the tree at one time."""
        if self.admit is not None:
            self.admit()
        if self.clock is None:
            self.tree.tick()
            return
        with self.clock.tick():
            self.tree.tick()

    def run(self, until: Callable[[], bool] | None = None) -> None:
        next_tick = next_step = time.monotonic()
        while not self.stopping.is_set():
            now = time.monotonic()
            if self.step is not None and now >= next_step:
                self.step()
                next_step += self.step_period
            if now >= next_tick:
                self.tick()
                next_tick += self.period
                if until is not None and until():
                    return
            self.poll()
            wake = min(next_tick, next_step) if self.step is not None else next_tick
            time.sleep(max(0.0, min(wake - time.monotonic(), 0.01)))
