"""Hearing: what a recogniser (or the simulated operator) passes on to the cell."""

from __future__ import annotations

from app.cell import CellConfig
from modalities.speech import UtteranceParser, UtteranceQueue
from skills.clock import Clock
from skills.events import EventLog
from skills.snap.inputs import SnapInputs


class Hearing:
    """What a recogniser passes on: the transcript is logged, parsed, queued for the tree and
    given to the speech strategies."""

    def __init__(self, cell: CellConfig, clock: Clock, events: EventLog, utterances: UtteranceQueue,
                 inputs: SnapInputs) -> None:  # fmt: skip
        self.parser = UtteranceParser(cell)
        self.clock, self.events, self.utterances, self.inputs = clock, events, utterances, inputs

    def hear(self, text: str) -> None:
        now = self.clock()
        utterance = self.parser.parse(text)
        self.events.record("heard", text=text)
        self.utterances.push(now, utterance)
        self.inputs.add_utterance(now, utterance)
