"""The gate between the threads that make a live cell's inputs and the tick that reads them."""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from modalities.detection import Detection
from modalities.refinery import GesturePoint
from skills.clock import Clock
from skills.hearing import Hearing
from skills.snap.inputs import SnapInputs


class InputGate:
    """Inputs from the threads that make them (a camera's, a recogniser's, ROS callbacks) wait
    here; :meth:`admit`, called by the tick loop just before each tick, hands them on in the
    order they came. A tick sees each input whole or not at all, never one that arrived
    half-way through it, and a recording (whose taps see the inputs as they are let in)
    holds each between the tick that did not see it and the one that did: the order a
    replay feeds them back.

    The writers are those of :class:`~skills.snap.inputs.SnapInputs` (``add_gesture``,
    ``set_operator``, ``set_detections``, an :class:`~skills.snap.inputs.InputWriter`) and
    :meth:`hear` (:meth:`Hearing.hear`, the utterance stamped when it was heard, not when it
    was let in).

    Args:
        inputs: what the snap servers read.
        hearing: where transcripts go.
        clock: stamps each transcript as it comes.
    """

    def __init__(self, inputs: SnapInputs, hearing: Hearing, clock: Clock) -> None:
        self.inputs, self.hearing, self.clock = inputs, hearing, clock
        self._waiting: deque[tuple[Callable[..., Any], tuple[Any, ...]]] = deque()
        self._lock = threading.Lock()

    def _post(self, write: Callable[..., Any], *args: Any) -> None:
        with self._lock:
            self._waiting.append((write, args))

    def add_gesture(self, point: GesturePoint) -> None:
        self._post(self.inputs.add_gesture, point)

    def set_operator(self, person_id: int | None) -> None:
        self._post(self.inputs.set_operator, person_id)

    def set_detections(self, detections: Sequence[Detection], stamp: float | None = None) -> None:
        self._post(self.inputs.set_detections, list(detections), stamp)

    def hear(self, text: str, confidence: float | None = None) -> None:
        """A transcript (``confidence`` as for :meth:`Hearing.hear`), heard now."""
        self._post(self.hearing.hear, text, confidence, self.clock())

    @property
    def waiting(self) -> int:
        """How many inputs wait for the next tick."""
        with self._lock:
            return len(self._waiting)

    def admit(self) -> int:
        """Every input waiting, handed on in the order it came (on the calling thread, the
        tick loop's). The number let in."""
        with self._lock:
            waiting, self._waiting = self._waiting, deque()
        for write, args in waiting:
            write(*args)
        return len(waiting)
