"""The stop detector: the cell's stop words spotted on every block of audio, apart from the
command recogniser and its queue (pocketsphinx keyword spotting, one threshold per word),
handed on only where a stop word ends what was said.

It errs on the side of a stop, but not at any price: a spotted word is handed on at once
only when the operator then falls quiet (``confirm_quiet_s`` of quiet by the Silero VAD
after the word), as a stop is said: alone, or at the end of "no no stop". A spotted word
that more speech follows ("put it on top of the laptop", "the shop is closed", "a stock
of bolts") is not handed on: the recogniser hears the whole utterance
and its transcript, parsed, stops the cell if a stop word is in it (the parser takes a stop
word anywhere). Spotting whatever was said mid-sentence made the cell stop on 27-30 % of
ordinary commands (issue 23); the figures are under ``THRESHOLDS``.

Each utterance is spotted afresh: the keyword search and pocketsphinx's cepstral mean start
anew where the VAD hears speech begin (with ``before_s`` of the audio before it), and the
decoder hears nothing between utterances, so that the same utterance gives the same stops
whatever was said before it.

A stop handed on is the transcript it is ("cancel"), which the parser reads as ``stop`` and
the queue lets overtake everything (:class:`~modalities.speech.UtteranceQueue`): it acts
through the same stop guard as a stop heard by the recogniser.
"""

from __future__ import annotations

import os
import tempfile
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.asr import SAMPLE_RATE, RecogniserError
from modalities.asr.sphinx import pronounceable, sphinx_model
from modalities.asr.vad import CHUNK, SileroVad
from modalities.cell import CellVocabulary
from modalities.speech import Utterance

BLOCK = CHUNK  # samples per step (32 ms): the latency added by the blocking, one VAD chunk

# Per-word spotting thresholds, chosen on the tuning voices of `python -m app bench asr`
# (espeak-ng en-us, en-gb-x-rp, en-us+f3; flite slt, rms, kal16), 20 dB white noise, each word
# alone and in four sentences, against 254 s of chit-chat and commands (recall / false stops,
# every word spotted wherever it was said):
#   stop    1e-15 0.70/2   1e-20 0.80/3   1e-25 0.93/11   1e-30 0.93/29   1e-35 1.00/54
#   cancel  1e-15 0.90/0   1e-20 0.90/0   1e-25 0.93/1    1e-30 0.97/2    1e-35 0.97/4
#   abort   1e-15 0.47/2   1e-20 0.53/4   1e-25 0.60/6    1e-30 0.73/14   1e-35 0.87/25
#   halt    1e-15 0.90/13  1e-20 1.00/23  1e-25 1.00/41
# "halt" is left to the recogniser. Handed on only where they end what was said (the tuning
# voices again, 1656 clips in 7 conditions, 46 min of speech without a stop word, 12 min of it
# sentences with "top", "shop", "stuff", "board", "salt"...): "abort" is spotted in 44 % of
# the utterances ending in it, for 20 more false stops an hour of ordinary speech (100 against
# 80 with stop and cancel alone) and 60 more in those sentences; kept, since Whisper alone
# heard it in 14 of 18 held-out clips and a missed stop is worse than a false one. "halt" at
# 1e-20 was spotted in 75 %, for 290 more false stops an hour of ordinary speech.
THRESHOLDS = MappingProxyType({"stop": 1e-25, "cancel": 1e-30, "abort": 1e-25})

# The cepstral mean every utterance starts from (pocketsphinx's, 13 coefficients): the one it
# reaches on the three command recordings of config/samples/voice. Its own start (40,3,-1,0...)
# spotted 62 of 108 tuning clips with a stop word, this one 69, for as many false stops (33 in
# 144 clips without); carrying the mean on from the audio before made the same utterance spot
# differently after different speech.
START_CMN = "49.72,3.448,-2.897,17.06,-2.28,1.603,-3.747,-14.18,1.4,-11.35,5.785,-1.35,-0.9745"


@dataclass(frozen=True)
class StopParams:
    """Attributes:
    thresholds: pocketsphinx keyword thresholds per stop word (smaller: more stops heard,
        more false stops); a stop word of the cell not in it is left to the recogniser.
    confirm_quiet_s: a spotted word is handed on once this long quiet follows it (seconds).
    speech_after_s: this much speech after a spotted word (beyond the word's own tail, one
        block) means it did not end what was said: it is not handed on (seconds).
    reset_quiet_s: this long quiet ends an utterance: the next is spotted afresh (seconds).
    before_s: the audio before an utterance's first speech chunk the spotting starts with.
    speech: a VAD chunk this likely speech is speech.
    """

    thresholds: Mapping[str, float] = field(default_factory=lambda: THRESHOLDS)
    confirm_quiet_s: float = 0.1
    speech_after_s: float = 0.1
    reset_quiet_s: float = 0.4
    before_s: float = 0.2
    speech: float = 0.35

    def __post_init__(self) -> None:
        for name in ("confirm_quiet_s", "speech_after_s", "reset_quiet_s", "before_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"StopParams.{name} must be positive, got {getattr(self, name)}")
        if not 0 < self.speech < 1:
            raise ValueError(f"StopParams.speech must be in (0, 1), got {self.speech}")


@dataclass(frozen=True)
class SpottedStop:
    """A stop word spotted: which, when its end was heard and when the quiet after it
    confirmed it (seconds into the stream)."""

    word: str
    at_s: float
    confirmed_s: float


@dataclass
class _Candidate:
    word: str
    at_s: float
    quiet: int = 0  # blocks of quiet since the word
    speech: int = 0  # blocks of speech since the word, past its tail


class StopSpotter:
    """Spots the cell's stop words that have a threshold in a stream (:meth:`feed`) or a
    recording (:meth:`spot`), and hands on those that end what was said; the others
    (several words, or too confusable) are left to the recogniser. With none to spot it
    spots nothing.

    Raises:
        RecogniserError: pocketsphinx missing, or a stop word it cannot pronounce.
    """

    def __init__(self, cell: CellVocabulary, params: StopParams | None = None, vad: SileroVad | None = None) -> None:
        from pocketsphinx import Decoder

        self.params = p = params or StopParams()
        hmm, dictionary = sphinx_model()
        self.words = tuple(w for w in cell.vocabulary.commands["stop"] if w in p.thresholds)
        missing = sorted(set(self.words) - pronounceable(dictionary))
        if missing:
            raise RecogniserError(f"{cell.source}: no pronunciation for the stop word(s) {', '.join(missing)} "
                                  f"in {dictionary}")  # fmt: skip
        self.decoder: Any = None
        self.vad: SileroVad | None = None
        self._samples = 0
        self._pending = np.zeros(0, np.int16)
        self._candidate: _Candidate | None = None
        self._quiet = 0  # blocks of quiet in a row
        self._in_utterance = False  # speech heard, and not yet reset_quiet_s of quiet after it
        self._before: deque[NDArray[np.int16]] = deque(maxlen=max(1, round(p.before_s * SAMPLE_RATE / BLOCK)))
        if not self.words:
            return
        with tempfile.NamedTemporaryFile("w", suffix=".kws", delete=False) as f:
            for w in self.words:
                f.write(f"{w} /{p.thresholds[w]:g}/\n")
            kws = f.name
        try:
            self.decoder = Decoder(hmm=hmm, dict=dictionary, kws=kws, samprate=SAMPLE_RATE, cmninit=START_CMN,
                                   logfn=os.devnull)  # fmt: skip
        finally:
            os.unlink(kws)
        self.vad = vad or SileroVad()
        self.decoder.start_utt()

    def reset(self) -> None:
        """A fresh stream: nothing pending, and the search, cepstral mean and VAD as new."""
        self._samples = 0
        self._pending = np.zeros(0, np.int16)
        self._candidate = None
        self._quiet, self._in_utterance = 0, False
        self._before.clear()
        self._restart()
        if self.vad is not None:
            self.vad.reset()

    def _restart(self) -> None:
        """The search and the cepstral mean as new (``START_CMN``, its running sums emptied)."""
        if self.decoder is not None:
            self.decoder.end_utt()
            self.decoder.reinit_feat()
            self.decoder.start_utt()

    def feed(self, audio: NDArray[np.int16]) -> list[SpottedStop]:
        """The stop words handed on in ``audio`` (the next samples of the stream): each one
        once the quiet after it is heard."""
        found: list[SpottedStop] = []
        if self.decoder is None or self.vad is None:
            return found
        audio = np.ascontiguousarray(audio, dtype="<i2").reshape(-1)
        self._pending = np.concatenate([self._pending, audio])
        p, per_s = self.params, SAMPLE_RATE / BLOCK
        while len(self._pending) >= BLOCK:
            block, self._pending = self._pending[:BLOCK], self._pending[BLOCK:]
            self._samples += BLOCK
            now = self._samples / SAMPLE_RATE
            speech = self.vad.probability(block) >= p.speech
            if not self._in_utterance:  # the decoder hears nothing between utterances
                self._before.append(block)
                if not speech:
                    continue
                self._in_utterance, self._quiet = True, 0
                self._restart()
                for b in self._before:  # the onset, and this block
                    self.decoder.process_raw(b.tobytes(), False, False)
                self._before.clear()
            else:
                self.decoder.process_raw(block.tobytes(), False, False)
            self._quiet = 0 if speech else self._quiet + 1
            c = self._candidate
            if c is not None:
                if speech:
                    c.speech += 1
                    c.quiet = 0
                else:
                    c.quiet += 1
                if c.speech > (1 + p.speech_after_s * per_s):  # the word's tail, then more words
                    self._candidate = None
                elif c.quiet >= p.confirm_quiet_s * per_s:
                    found.append(SpottedStop(c.word, c.at_s, now))
                    self._candidate = None
            hyp = self.decoder.hyp()
            if hyp is not None:
                word = hyp.hypstr.split()[0] if hyp.hypstr.split() else self.words[0]
                self._candidate = _Candidate(word, now)  # a later word replaces an earlier one
                self.decoder.end_utt()  # spot afresh after each word
                self.decoder.start_utt()
            if self._candidate is None and self._quiet >= p.reset_quiet_s * per_s:
                self._in_utterance = False
        return found

    def spot(self, audio: NDArray[np.int16]) -> list[SpottedStop]:
        """Every stop word handed on in a whole recording (followed by the quiet that would
        come after it)."""
        self.reset()
        tail = np.zeros(round((self.params.confirm_quiet_s + 0.1) * SAMPLE_RATE), np.int16)
        found = self.feed(np.concatenate([np.asarray(audio, np.int16).reshape(-1), tail]))
        self.reset()
        return found


def with_spotted_stop(utterance: Utterance, spotted: list[SpottedStop]) -> Utterance:
    """What the cell ends up doing with one recording: a stop spotted in it is the command
    unless the recogniser understood something else in it (then the stop was acted on first,
    and the command follows: a false stop must not eat a command)."""
    if spotted and not utterance.understood:
        return Utterance(utterance.text, "stop")
    return utterance
