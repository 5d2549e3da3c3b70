"""From a transcript to an :class:`Utterance`, using the cell's vocabulary.

Phrases are matched greedily, longest first, on normalised words (lowercase, punctuation
dropped), so "pick up the big bolt" is the command ``pick`` (through the synonym "pick up")
and the class ``big_bolt``; class names are also heard in the plural ("the big bolts").
Filler words ("please", "the", "it", "me"...) are skipped; words that mean nothing in the
cell are kept in ``unknown``. When "stop" (or a synonym) is anywhere in the transcript the
command is ``stop``: a stop always wins.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from modalities.cell import CellVocabulary

_WORD = re.compile(r"[a-z0-9']+")


@dataclass(frozen=True)
class Utterance:
    """What the operator said, as the cell understands it.

    Attributes:
        text: the transcript as heard.
        command: ``pick``, ``place``, ``give``, ``stop``, ``repeat`` or None.
        object_class: a class id named ("big bolt" -> ``big_bolt``), or None.
        group: a group id named ("bolts" -> ``bolt``), or None.
        area: a place area id named, or None.
        answer: ``yes`` or ``no`` when the operator answered, else None.
        unknown: words that are neither phrases of the cell nor fillers.
    """

    text: str
    command: str | None = None
    object_class: str | None = None
    group: str | None = None
    area: str | None = None
    answer: str | None = None
    unknown: tuple[str, ...] = ()

    @property
    def understood(self) -> bool:
        """True when anything in it means something to the cell."""
        return any(v is not None for v in (self.command, self.object_class, self.group, self.area, self.answer))


class UtteranceParser:
    """Parses transcripts with one cell's vocabulary, class, group and area names."""

    def __init__(self, cell: CellVocabulary) -> None:
        table: dict[tuple[str, ...], tuple[str, str]] = {}
        v = cell.vocabulary
        for command, phrases in v.commands.items():
            table.update({_words(p): ("command", command) for p in phrases})
        table.update({_words(p): ("answer", "yes") for p in v.yes})
        table.update({_words(p): ("answer", "no") for p in v.no})
        for c in cell.classes.values():
            table.update({_plural(_words(n)): ("object_class", c.id) for n in c.names})  # "big bolts"
            table.update({_words(n): ("object_class", c.id) for n in c.names})
        for g in cell.groups.values():
            table.update({_words(n): ("group", g.id) for n in g.names})
        for a in cell.areas.values():
            table.update({_words(n): ("area", a.id) for n in a.names})
        fillers = {_words(f): ("filler", "") for f in v.fillers}
        # a filler never hides a meaningful phrase ("it" as filler, "pick it" still a command)
        self._table = fillers | table
        self._longest = max((len(k) for k in self._table), default=1)

    def parse(self, text: str) -> Utterance:
        words = _words(text)
        found: dict[str, str] = {}
        commands: list[str] = []
        unknown: list[str] = []
        i = 0
        while i < len(words):
            for n in range(min(self._longest, len(words) - i), 0, -1):
                match = self._table.get(words[i : i + n])
                if match is not None:
                    kind, value = match
                    if kind == "command":
                        commands.append(value)
                    elif kind != "filler":
                        found.setdefault(kind, value)
                    i += n
                    break
            else:
                unknown.append(words[i])
                i += 1
        command = "stop" if "stop" in commands else (commands[0] if commands else None)
        return Utterance(
            text,
            command,
            found.get("object_class"),
            found.get("group"),
            found.get("area"),
            found.get("answer"),
            tuple(unknown),
        )


def _plural(words: tuple[str, ...]) -> tuple[str, ...]:
    last = words[-1]
    return (*words[:-1], last + ("es" if last.endswith(("s", "x", "ch", "sh")) else "s"))


def _words(text: str) -> tuple[str, ...]:
    return tuple(_WORD.findall(text.lower()))


class UtteranceQueue:
    """Utterances waiting for the decision layer, each consumed once (thread-safe: a speech
    recogniser or a ROS callback pushes, the tree's data gathering pops)."""

    def __init__(self) -> None:
        import threading
        from collections import deque

        self._lock = threading.Lock()
        self._queue: deque[tuple[float, Utterance]] = deque()

    def push(self, stamp: float, utterance: Utterance) -> None:
        with self._lock:
            self._queue.append((stamp, utterance))

    def pop(self) -> tuple[float, Utterance] | None:
        """The next utterance; a "stop" waiting anywhere in the queue overtakes everything
        heard before it (those are dropped: the stop supersedes them), so a stop never waits
        behind a backlog. What was heard after the stop stays queued."""
        with self._lock:
            for i, (_, u) in enumerate(self._queue):
                if u.command == "stop":
                    for _ in range(i):
                        self._queue.popleft()
                    return self._queue.popleft()
            return self._queue.popleft() if self._queue else None

    def clear(self) -> None:
        with self._lock:
            self._queue.clear()

    def __len__(self) -> int:
        with self._lock:
            return len(self._queue)
