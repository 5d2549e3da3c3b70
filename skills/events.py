"""The event log: everything the cell hears, says, selects and does, stamped on the clock.

Kinds used: ``heard`` (text), ``said`` (text), ``unsaid`` (text, waited_s: a said line dropped
from the voice's backlog as stale), ``snap`` (target, server...), ``skill``
(skill, target, area, ok), ``error`` (what went wrong), ``decision`` (the tree's choices).
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from skills.clock import Clock

LIVE_EVENTS = 10_000  # what a live run keeps of its event log (a few hours of a busy cell)


@dataclass(frozen=True)
class Event:
    t: float
    kind: str
    fields: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"t": round(self.t, 4), "kind": self.kind, **self.fields}


class EventLog:
    """An append-only log of events; listeners see each as it is recorded.

    Args:
        keep: with a number, only the newest ``keep`` events are kept (a live run, which goes
            on for hours); None keeps all (a scenario, whose report lists them all).
    """

    def __init__(self, clock: Clock, keep: int | None = None) -> None:
        if keep is not None and keep < 1:
            raise ValueError(f"keep must be at least 1 or None, got {keep}")
        self.clock = clock
        self.events: deque[Event] = deque(maxlen=keep)
        self.listeners: list[Callable[[Event], None]] = []
        self._lock = threading.Lock()

    def record(self, kind: str, /, **fields: Any) -> Event:
        event = Event(self.clock(), kind, fields)
        with self._lock:
            self.events.append(event)
        for listener in self.listeners:
            listener(event)
        return event

    def of(self, kind: str) -> list[Event]:
        with self._lock:
            return [e for e in self.events if e.kind == kind]
