"""Voice activity detection with the Silero VAD (v6, ONNX, run by onnxruntime): a speech
probability per 32 ms chunk, streamed with the model's state, and the cutting of audio into
utterances (with the audio before the detected start kept).

Raises :class:`~modalities.asr.AudioError` nowhere; a missing model file is a
:class:`~modalities.models.ModelError` (``make models`` fetches it).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from modalities.asr import SAMPLE_RATE
from modalities.asr.models import SILERO_VAD
from modalities.models import locate

CHUNK = 512  # samples per VAD step at 16 kHz (32 ms)
_CONTEXT = 64  # samples of the previous chunk the model sees with each one


class SileroVad:
    """Speech probabilities of consecutive 512-sample chunks; :meth:`reset` between streams."""

    def __init__(self, model: Path | None = None) -> None:
        import onnxruntime

        opts = onnxruntime.SessionOptions()
        opts.inter_op_num_threads = opts.intra_op_num_threads = 1
        opts.log_severity_level = 4
        path = model or locate(SILERO_VAD)
        self.session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"], sess_options=opts)
        self.reset()

    def reset(self) -> None:
        self._h = np.zeros((1, 1, 128), np.float32)
        self._c = np.zeros((1, 1, 128), np.float32)
        self._context = np.zeros(_CONTEXT, np.float32)

    def probability(self, chunk: NDArray[np.int16]) -> float:
        """P(speech) of one ``CHUNK``-sample chunk, following the chunks before it."""
        x = np.asarray(chunk, np.float32) / 32768.0
        batch = np.concatenate([self._context, x])[None, :]
        out, self._h, self._c = self.session.run(None, {"input": batch, "h": self._h, "c": self._c})
        self._context = x[-_CONTEXT:]
        return float(np.asarray(out).reshape(-1)[0])


@dataclass(frozen=True)
class VadParams:
    """Attributes:
    start: a chunk this likely speech starts an utterance.
    end: chunks below this are quiet.
    quiet_s: this long quiet ends the utterance.
    before_s: audio kept from before the detected start (the first word's onset).
    after_s: audio kept after the last speech chunk.
    min_speech_s: shorter bursts (a click, a cough's edge) are no utterance.
    max_s: an utterance is cut here at the latest.
    """

    start: float = 0.5
    end: float = 0.35
    quiet_s: float = 0.4
    before_s: float = 0.3
    after_s: float = 0.2
    min_speech_s: float = 0.12
    max_s: float = 10.0


@dataclass(frozen=True)
class Cut:
    """An utterance cut from a stream, with ``before_s`` of audio before its first speech and
    ``after_s`` after its last.

    Attributes:
        audio: its samples.
        final: True once ``quiet_s`` of quiet ended it. False for a draft, cut as soon as
            ``after_s`` of quiet follows its speech: the very samples the final cut will
            hold unless speech resumes first (then a final cut with more follows), so that a
            recogniser can start on it while the quiet is still being heard.
    """

    audio: NDArray[np.int16]
    final: bool


class Segmenter:
    """Cuts a stream of 16 kHz audio into utterances: :meth:`feed` takes any number of
    samples and yields the cuts made in them: each utterance that ended, and (``drafts``)
    each draft before it."""

    def __init__(self, vad: SileroVad, params: VadParams | None = None, drafts: bool = False) -> None:
        self.vad, self.p, self.drafts = vad, params or VadParams(), drafts
        self._pending = np.zeros(0, np.int16)
        self._before: deque[NDArray[np.int16]] = deque(maxlen=max(1, round(self.p.before_s * SAMPLE_RATE / CHUNK)))
        self._current: list[NDArray[np.int16]] = []
        self._speech = self._quiet = 0

    def feed(self, audio: NDArray[np.int16]) -> Iterator[Cut]:
        self._pending = np.concatenate([self._pending, np.asarray(audio, np.int16).reshape(-1)])
        while len(self._pending) >= CHUNK:
            chunk, self._pending = self._pending[:CHUNK], self._pending[CHUNK:]
            done = self._step(chunk)
            if done is not None:
                yield done

    def flush(self) -> NDArray[np.int16] | None:
        """The utterance still open at the end of the stream, if it is long enough."""
        out = self._close() if self._current else None
        self.vad.reset()
        return out

    def _step(self, chunk: NDArray[np.int16]) -> Cut | None:
        p = self.vad.probability(chunk)
        per_s = SAMPLE_RATE / CHUNK
        if not self._current:
            if p >= self.p.start:
                self._current = [*self._before, chunk]
                self._speech, self._quiet = 1, 0
                self._before.clear()
            else:
                self._before.append(chunk)
            return None
        self._current.append(chunk)
        if p >= self.p.end:
            self._speech += 1
            self._quiet = 0
        else:
            self._quiet += 1
        if self._quiet >= self.p.quiet_s * per_s or len(self._current) >= self.p.max_s * per_s:
            done = self._close()
            return Cut(done, final=True) if done is not None else None
        if self.drafts and self._quiet == max(self._keep_quiet, 1) and self._speech >= self.p.min_speech_s * per_s:
            return Cut(self._kept(), final=False)
        return None

    @property
    def _keep_quiet(self) -> int:
        """Chunks of quiet kept after the last speech (``after_s``)."""
        return round(self.p.after_s * SAMPLE_RATE / CHUNK)

    def _kept(self) -> NDArray[np.int16]:
        """The utterance so far, with ``after_s`` of its quiet at most."""
        return np.concatenate(self._current[: len(self._current) - max(self._quiet - self._keep_quiet, 0)])

    def _close(self) -> NDArray[np.int16] | None:
        kept, speech = self._kept(), self._speech
        self._current, self._speech, self._quiet = [], 0, 0
        if speech < self.p.min_speech_s * SAMPLE_RATE / CHUNK:
            return None
        return kept


def utterances(vad: SileroVad, audio: NDArray[np.int16], params: VadParams | None = None) -> list[NDArray[np.int16]]:
    """The utterances in a whole recording (a WAV file), each with its margins."""
    vad.reset()
    cut = Segmenter(vad, params)
    padded = np.concatenate([np.asarray(audio, np.int16), np.zeros(CHUNK * 16, np.int16)])  # the end's quiet
    found = [c.audio for c in cut.feed(padded)]  # no drafts: every cut is final
    last = cut.flush()
    return [*found, *([last] if last is not None else [])]
