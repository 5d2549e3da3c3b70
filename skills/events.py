"""The event log: everything the cell hears, says, selects and does, stamped on the clock.

Kinds used: ``heard`` (text), ``said`` (text), ``snap`` (target, server...), ``skill``
(skill, target, area, ok), ``error`` (what went wrong), ``decision`` (the tree's choices).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from skills.clock import Clock


@dataclass(frozen=True)
class Event:
    t: float
    kind: str
    fields: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"t": round(self.t, 4), "kind": self.kind, **self.fields}


class EventLog:
    """An append-only list of events; listeners see each as it is recorded."""

    def __init__(self, clock: Clock) -> None:
        self.clock = clock
        self.events: list[Event] = []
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
