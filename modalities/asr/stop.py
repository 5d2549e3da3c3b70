"""The stop detector: the cell's stop words spotted on every block of audio, apart from the
command recogniser and its queue (pocketsphinx keyword spotting, one threshold per word).

It errs on the side of a stop: a false stop is safe, a missed or late one is not. A spotted
word is handed on as the transcript it is ("halt"), which the parser reads as ``stop`` and
the queue lets overtake everything (:class:`~modalities.speech.UtteranceQueue`), so it acts
through the same stop guard as a stop heard by the recogniser.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.asr import SAMPLE_RATE, RecogniserError
from modalities.asr.sphinx import pronounceable, sphinx_model
from modalities.cell import CellVocabulary
from modalities.speech import Utterance

BLOCK = 480  # samples per step (30 ms): the latency added by the blocking

# Per-word spotting thresholds, chosen on the tuning voices of `python -m app bench asr`
# (espeak-ng en-us, en-gb-x-rp, en-us+f3; flite slt, rms, kal16), 20 dB white noise, each word
# alone and in four sentences, against 254 s of chit-chat and commands (recall / false stops):
#   stop    1e-15 0.70/2   1e-20 0.80/3   1e-25 0.93/11   1e-30 0.93/29   1e-35 1.00/54
#   cancel  1e-15 0.90/0   1e-20 0.90/0   1e-25 0.93/1    1e-30 0.97/2    1e-35 0.97/4
#   abort   1e-15 0.47/2   1e-20 0.53/4   1e-25 0.60/6    1e-30 0.73/14   1e-35 0.87/25
#   halt    1e-15 0.90/13  1e-20 1.00/23  1e-25 1.00/41
# "halt" is left to the recogniser: at its strictest it stopped the cell 13 times in those
# 254 s ("pick up the big bolt" -> halt); a word not listed here is not spotted.
THRESHOLDS = MappingProxyType({"stop": 1e-25, "cancel": 1e-30, "abort": 1e-25})


@dataclass(frozen=True)
class StopParams:
    """Attributes:
    thresholds: pocketsphinx keyword thresholds per stop word (smaller: more stops heard,
        more false stops); a stop word of the cell not in it is left to the recogniser.
    """

    thresholds: Mapping[str, float] = field(default_factory=lambda: THRESHOLDS)


@dataclass(frozen=True)
class SpottedStop:
    """A stop word spotted: which, and when its end was heard (seconds into the stream)."""

    word: str
    at_s: float


class StopSpotter:
    """Spots the cell's stop words that have a threshold in a stream (:meth:`feed`) or a
    recording (:meth:`spot`); the others (several words, or too confusable) are left to the
    recogniser. With none to spot it spots nothing.

    Raises:
        RecogniserError: pocketsphinx missing, or a stop word it cannot pronounce.
    """

    def __init__(self, cell: CellVocabulary, params: StopParams | None = None) -> None:
        from pocketsphinx import Decoder

        self.params = p = params or StopParams()
        hmm, dictionary = sphinx_model()
        self.words = tuple(w for w in cell.vocabulary.commands["stop"] if w in p.thresholds)
        missing = sorted(set(self.words) - pronounceable(dictionary))
        if missing:
            raise RecogniserError(f"{cell.source}: no pronunciation for the stop word(s) {', '.join(missing)} "
                                  f"in {dictionary}")  # fmt: skip
        self.decoder: Any = None
        self._samples = 0
        if not self.words:
            return
        with tempfile.NamedTemporaryFile("w", suffix=".kws", delete=False) as f:
            for w in self.words:
                f.write(f"{w} /{p.thresholds[w]:g}/\n")
            kws = f.name
        try:
            self.decoder = Decoder(hmm=hmm, dict=dictionary, kws=kws, samprate=SAMPLE_RATE, logfn=os.devnull)
        finally:
            os.unlink(kws)
        self.decoder.start_utt()

    def reset(self) -> None:
        self._samples = 0
        if self.decoder is not None:
            self.decoder.end_utt()
            self.decoder.start_utt()

    def feed(self, audio: NDArray[np.int16]) -> list[SpottedStop]:
        """The stop words whose end is in ``audio`` (the next samples of the stream)."""
        audio = np.ascontiguousarray(audio, dtype="<i2").reshape(-1)
        found: list[SpottedStop] = []
        if self.decoder is None:
            return found
        for i in range(0, len(audio), BLOCK):
            block = audio[i : i + BLOCK]
            self.decoder.process_raw(block.tobytes(), False, False)
            self._samples += len(block)
            hyp = self.decoder.hyp()
            if hyp is not None:
                word = hyp.hypstr.split()[0] if hyp.hypstr.split() else self.words[0]
                found.append(SpottedStop(word, self._samples / SAMPLE_RATE))
                self.decoder.end_utt()  # spot afresh after each word
                self.decoder.start_utt()
        return found

    def spot(self, audio: NDArray[np.int16]) -> list[SpottedStop]:
        """Every stop word in a whole recording."""
        self.reset()
        found = self.feed(audio)
        self.reset()
        return found


def with_spotted_stop(utterance: Utterance, spotted: list[SpottedStop]) -> Utterance:
    """What the cell ends up doing with one recording: a stop spotted in it is the command
    unless the recogniser understood something else in it (then the stop was acted on first,
    and the command follows: a false stop must not eat a command)."""
    if spotted and not utterance.understood:
        return Utterance(utterance.text, "stop")
    return utterance
