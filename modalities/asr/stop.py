"""The stop detector: at every end of speech (the operator falls quiet), a network judges
whether a stop word ended what was said, apart from the command recogniser and its queue.

A stop is said alone, or at the end of "no no stop": the detector waits for
``confirm_quiet_s`` of quiet by the Silero VAD after speech, then the stop-word network
(:mod:`modalities.asr.stop_words`) judges the last second up to that moment, and a stop word
it gives at least its threshold (:data:`THRESHOLDS`) is handed on at once. A stop word that
more speech follows ("stop the robot", "put it on top of the laptop") ends no pause: the
recogniser hears the whole utterance and its transcript, parsed, stops the cell if a stop
word is in it (the parser takes a stop word anywhere). There is no second stage: what the
network hands on is acted on, and nothing takes it back.

Each utterance is judged alone: the window starts ``before_s`` before the VAD heard its
speech begin (zeros before that), so that the same utterance gives the same stops whatever
was said before it.

A stop handed on is the transcript it is ("cancel"), which the parser reads as ``stop`` and
the queue lets overtake everything (:class:`~modalities.speech.HeardUtterances`): it acts
through the same stop guard as a stop heard by the recogniser.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from modalities.asr import SAMPLE_RATE, RecogniserError
from modalities.asr.stop_words import CLASSES, WINDOW, StopWordNet
from modalities.asr.vad import CHUNK, SileroVad
from modalities.cell import CellVocabulary
from modalities.speech import Utterance

BLOCK = CHUNK  # samples per step (32 ms): the latency added by the blocking, one VAD chunk

# The network's probability a stop word needs to be handed on, chosen on the validation
# voices of `python -m app train-stop` (never trained on, never the bench's held-out ones).
# Low, because a missed stop is worse than a false one: "abort" at 0.9 would halve the false
# stops on held-out commands ("a bolt", "the bolt" sound like it), but hand on a third fewer
# aborts. "halt" has none: the network does not know it, the recogniser hears it.
THRESHOLDS = MappingProxyType({"stop": 0.05, "cancel": 0.05, "abort": 0.05})


@dataclass(frozen=True)
class StopParams:
    """Attributes:
    thresholds: the network's probability each stop word needs (smaller: more stops heard,
        more false stops); a stop word of the cell not in it is left to the recogniser.
    confirm_quiet_s: a pause is this long quiet after speech: the network judges it (seconds).
    reset_quiet_s: this long quiet ends an utterance: the next is judged alone (seconds).
    before_s: the audio before an utterance's first speech chunk its window starts with.
    speech: a VAD chunk this likely speech is speech.
    """

    thresholds: Mapping[str, float] = field(default_factory=lambda: THRESHOLDS)
    confirm_quiet_s: float = 0.1
    reset_quiet_s: float = 0.4
    before_s: float = 0.2
    speech: float = 0.35

    def __post_init__(self) -> None:
        for name in ("confirm_quiet_s", "reset_quiet_s", "before_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"StopParams.{name} must be positive, got {getattr(self, name)}")
        if not 0 < self.speech < 1:
            raise ValueError(f"StopParams.speech must be in (0, 1), got {self.speech}")
        for word, p in self.thresholds.items():
            if not 0 < p < 1:
                raise ValueError(f"StopParams.thresholds[{word!r}] must be in (0, 1), got {p}")


@dataclass(frozen=True)
class SpottedStop:
    """A stop word handed on: which, when the speech it ended was last heard and when the quiet
    after it confirmed it (seconds into the stream)."""

    word: str
    at_s: float
    confirmed_s: float


@dataclass(frozen=True)
class Pause:
    """An end of speech: when the speech was last heard, when the quiet after it was long enough
    (seconds into the stream), and the window the network judges there (:data:`WINDOW`
    samples, zeros before the utterance)."""

    speech_end_s: float
    confirmed_s: float
    window: NDArray[np.int16]


class PauseFinder:
    """The pauses of a stream (:meth:`feed`): each end of speech that ``confirm_quiet_s`` of
    quiet follows, with the utterance's last second up to that moment."""

    def __init__(self, params: StopParams, vad: SileroVad) -> None:
        self.params, self.vad = params, vad
        self._samples = 0
        self._pending = np.zeros(0, np.int16)
        self._utterance: deque[NDArray[np.int16]] = deque(maxlen=-(-WINDOW // BLOCK))
        self._before: deque[NDArray[np.int16]] = deque(maxlen=max(1, round(params.before_s * SAMPLE_RATE / BLOCK)))
        self._quiet = 0  # blocks of quiet in a row
        self._in_utterance = False  # speech heard, and not yet reset_quiet_s of quiet after it
        self._armed = False  # speech heard since the last pause
        self._speech_end = 0  # samples into the stream at the end of the last speech block

    def reset(self) -> None:
        """A fresh stream: nothing pending, no utterance, and the VAD as new."""
        self._samples = 0
        self._pending = np.zeros(0, np.int16)
        self._utterance.clear()
        self._before.clear()
        self._quiet, self._in_utterance, self._armed, self._speech_end = 0, False, False, 0
        self.vad.reset()

    def feed(self, audio: NDArray[np.int16]) -> Iterator[Pause]:
        """The pauses in ``audio`` (the next samples of the stream)."""
        audio = np.ascontiguousarray(audio, dtype="<i2").reshape(-1)
        self._pending = np.concatenate([self._pending, audio])
        p, per_s = self.params, SAMPLE_RATE / BLOCK
        while len(self._pending) >= BLOCK:
            block, self._pending = self._pending[:BLOCK], self._pending[BLOCK:]
            self._samples += BLOCK
            speech = self.vad.probability(block) >= p.speech
            if not self._in_utterance:
                self._before.append(block)
                if not speech:
                    continue
                self._in_utterance = True
                self._utterance.clear()
                self._utterance.extend(self._before)  # the onset, and this block
                self._before.clear()
            else:
                self._utterance.append(block)
            if speech:
                self._quiet, self._armed, self._speech_end = 0, True, self._samples
                continue
            self._quiet += 1
            if self._armed and self._quiet >= p.confirm_quiet_s * per_s:
                self._armed = False
                heard = np.concatenate(self._utterance)[-WINDOW:]
                yield Pause(self._speech_end / SAMPLE_RATE, self._samples / SAMPLE_RATE,
                            np.concatenate([np.zeros(WINDOW - len(heard), np.int16), heard]))  # fmt: skip
            if self._quiet >= p.reset_quiet_s * per_s:
                self._in_utterance = False

    def pauses(self, audio: NDArray[np.int16]) -> list[Pause]:
        """Every pause in a whole recording, followed by the quiet that would come after it."""
        self.reset()
        tail = np.zeros(round((self.params.confirm_quiet_s + 0.1) * SAMPLE_RATE), np.int16)
        found = list(self.feed(np.concatenate([np.asarray(audio, np.int16).reshape(-1), tail])))
        self.reset()
        return found


class StopSpotter:
    """Judges every pause of a stream (:meth:`feed`) or a recording (:meth:`spot`) with the
    stop-word network and hands on the stop words that end what was said; the cell's other
    stop words (several words, or unknown to the network) are left to the recogniser. With
    none to spot it spots nothing.

    Raises:
        RecogniserError: a stop word given a threshold that the network does not know, or the
            network's weights missing or not the ones pinned.
    """

    def __init__(self, cell: CellVocabulary, params: StopParams | None = None, vad: SileroVad | None = None,
                 net: StopWordNet | None = None) -> None:  # fmt: skip
        self.params = p = params or StopParams()
        unknown = sorted(set(p.thresholds) - set(CLASSES[1:]))
        if unknown:
            raise RecogniserError(f"{cell.source}: the stop-word network does not know {', '.join(unknown)} "
                                  f"(it knows {', '.join(CLASSES[1:])})")  # fmt: skip
        self.words = tuple(w for w in cell.vocabulary.commands["stop"] if w in p.thresholds)
        self.net: StopWordNet | None = None
        self.finder: PauseFinder | None = None
        if self.words:
            self.net = net or StopWordNet()
            self.finder = PauseFinder(p, vad or SileroVad())

    def reset(self) -> None:
        """A fresh stream: nothing pending, no utterance, and the VAD as new."""
        if self.finder is not None:
            self.finder.reset()

    def judged(self, pause: Pause) -> SpottedStop | None:
        """The stop word handed on at ``pause``: the one furthest over its threshold."""
        assert self.net is not None
        p = self.net.judge(pause.window)
        word = max(self.words, key=lambda w: p[w] / self.params.thresholds[w])
        return (
            SpottedStop(word, pause.speech_end_s, pause.confirmed_s)
            if p[word] >= self.params.thresholds[word]
            else None
        )

    def feed(self, audio: NDArray[np.int16]) -> list[SpottedStop]:
        """The stop words handed on in ``audio`` (the next samples of the stream): each one
        once the quiet after it is heard."""
        if self.finder is None:
            return []
        return [s for pause in self.finder.feed(audio) if (s := self.judged(pause)) is not None]

    def spot(self, audio: NDArray[np.int16]) -> list[SpottedStop]:
        """Every stop word handed on in a whole recording (followed by the quiet that would
        come after it)."""
        if self.finder is None:
            return []
        return [s for pause in self.finder.pauses(audio) if (s := self.judged(pause)) is not None]


def with_spotted_stop(utterance: Utterance, spotted: list[SpottedStop]) -> Utterance:
    """What the cell ends up doing with one recording: a stop spotted in it is the command
    unless the recogniser understood something else in it (then the stop was acted on first,
    and the command follows: a false stop must not eat a command)."""
    if spotted and not utterance.understood:
        return Utterance(utterance.text, "stop")
    return utterance
