"""Hearing: what a recogniser (or the simulated operator) passes on to the cell."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from modalities.asr.settings import SpeechConfig
from modalities.cell import CellVocabulary
from modalities.speech import Utterance, UtteranceParser, has_words
from skills.clock import Clock
from skills.events import EventLog
from skills.snap.inputs import SnapInputs


class HearingCell(CellVocabulary, Protocol):
    """What hearing reads of a cell: its vocabulary and names, and the speech settings."""

    @property
    def speech(self) -> SpeechConfig: ...


class Hearing:
    """What a recogniser passes on: the transcript is logged, parsed (a motion heard with a
    recogniser confidence below the cell's ``speech.min_confidence`` is unsure) and stored
    once, in ``inputs.utterances``: the tree consumes it from there, the speech strategies
    read it there."""

    def __init__(self, cell: HearingCell, clock: Clock, events: EventLog, inputs: SnapInputs) -> None:
        self.parser = UtteranceParser(cell)
        self.min_confidence = cell.speech.min_confidence
        self.clock, self.events, self.inputs = clock, events, inputs
        self.taps: list[Callable[[str, float | None, float], None]] = []  # see each transcript (a recording)
        self.understood: list[Callable[[Utterance, float], None]] = []  # see each utterance stored, and when

    def hear(self, text: str, confidence: float | None = None, at: float | None = None) -> Utterance:
        """``text`` heard at ``at`` (None: now); ``confidence`` in [0, 1] from a recogniser
        (None: typed, or a simulated operator, taken as sure). The utterance as the cell
        understood it. The taps see ``(text, confidence, at)``, the time filled in."""
        now = self.clock() if at is None else at
        for tap in self.taps:
            tap(text, confidence, now)
        if not has_words(text):  # silence, noise, control characters: nothing was said to the cell
            self.events.record("heard", text=text, ignored="no words")
            return Utterance(text)
        utterance = self.parser.heard(text, confidence, self.min_confidence)
        fields = {"confidence": None if confidence is None else round(confidence, 3), "doubt": utterance.doubt,
                  "refused": utterance.refused}  # fmt: skip
        self.events.record("heard", text=text, **{k: v for k, v in fields.items() if v is not None})
        self.inputs.utterances.push(now, utterance)
        for listener in self.understood:
            listener(utterance, now)
        return utterance
