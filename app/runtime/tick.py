"""The tick loop of a live run: the tree at the cell's rate on the monotonic clock."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import py_trees


class TickLoop:
    """Ticks ``tree`` (``BehaviourTree.tick()``, so its post-tick handlers run) at ``tick_hz``
    until told to stop.

    Args:
        poll: called on every pass of the loop (about 100 Hz): the speaker's queue.
        step: called at ``step_hz``: a simulated cell's camera frames.
    """

    def __init__(self, tree: py_trees.trees.BehaviourTree, tick_hz: float, poll: Callable[[], None],
                 step: Callable[[], None] | None = None, step_hz: float = 30.0) -> None:  # fmt: skip
        self.tree, self.period, self.poll = tree, 1.0 / tick_hz, poll
        self.step, self.step_period = step, 1.0 / step_hz
        self.stopping = threading.Event()

    def run(self, until: Callable[[], bool] | None = None) -> None:
        next_tick = next_step = time.monotonic()
        while not self.stopping.is_set():
            now = time.monotonic()
            if self.step is not None and now >= next_step:
                self.step()
                next_step += self.step_period
            if now >= next_tick:
                self.tree.tick()
                next_tick += self.period
                if until is not None and until():
                    return
            self.poll()
            wake = min(next_tick, next_step) if self.step is not None else next_tick
            time.sleep(max(0.0, min(wake - time.monotonic(), 0.01)))
