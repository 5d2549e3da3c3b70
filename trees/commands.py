"""The command queue: what a heard utterance does to the task, in one small pure class.

Only "stop" interrupts (the stop guard acts on it); a command heard while a task runs waits
(the latest one) and starts when the task ends; words that mean nothing to the cell are
answered with "not understood", busy or idle (a class, an area or a yes heard while busy are
the running task's to use).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from modalities.speech import Utterance

COMMANDS = ("pick", "place", "give", "repeat")


class Action(Enum):
    NOTHING = "nothing"
    STOP = "stop"  # the stop guard acts on it
    START = "start"  # the utterance becomes the task
    QUEUED = "queued"  # kept for when the task ends (and said)
    NOT_UNDERSTOOD = "not_understood"


@dataclass(frozen=True)
class Step:
    """What to do (``action``, with ``utterance``) and what waits afterwards (``pending``)."""

    action: Action
    utterance: Utterance | None
    pending: Utterance | None


class CommandQueue:
    """Decides, for an utterance heard (or None) while the task is ``busy_with`` (or idle),
    with ``pending`` waiting: start it, queue it, answer it, or nothing."""

    @staticmethod
    def step(heard: Utterance | None, busy_with: str | None, pending: Utterance | None) -> Step:
        if heard is not None and heard.command == "stop":
            return Step(Action.STOP, heard, pending)
        if busy_with is not None:
            if heard is not None and heard.command in COMMANDS:
                return Step(Action.QUEUED, heard, heard)  # the latest command waits
            if heard is not None and not heard.understood:  # words that mean nothing here: said so
                return Step(Action.NOT_UNDERSTOOD, heard, pending)
            return Step(Action.NOTHING, None, pending)  # a class, an area, a yes: the task's to use
        if heard is not None and heard.command in COMMANDS:
            return Step(Action.START, heard, None)
        if pending is not None:  # idle again: the waiting command starts
            return Step(Action.START, pending, None)
        if heard is not None:
            return Step(Action.NOT_UNDERSTOOD, heard, None)
        return Step(Action.NOTHING, None, None)
