"""Offline speech recognition with Whisper (on CTranslate2; tiny.en by
default, see :mod:`modalities.asr.models`), gated by the Silero VAD and primed with the
cell's vocabulary.

Per recording: the VAD cuts out the utterances (none: no transcript, so that noise and
typing never reach Whisper, which otherwise repeats its prompt on them); each is decoded
(CTranslate2's encoder and beam search, called directly) with an initial prompt made of
the cell's own phrases ("Pick up the big bolt. Put it in the left area. ..."), which makes
Whisper spell them as the cell does. When the cell has just asked something
(``answering``) the prompt is the answers instead ("Yes. No. The left one. The big bolt.
..."): a command prompt made Whisper write "the pipe", said to "which item?", as "pick the
pipe", a new command (issue 23). Free text comes out: the parser
(:class:`~modalities.speech.UtteranceParser`) maps it onto the cell's phrases or refuses
it. The confidence is the geometric mean of the tokens' probabilities times the
probability that there was speech at all. When the beam's first hypothesis is not the
cell's language, a nearly as likely one that is a stop or a motion may be taken
(:mod:`modalities.asr.nbest`), a motion then unsure.

The encoder sees the utterance padded to ``context_s`` (10 s), not to Whisper's 30 s window:
the encoder's cost grows with its input, and on the cell's short utterances 10 s decodes
3x faster (0.33 s median instead of 1.0-1.1 s on 2 cores) with as many intents right (255 of
300 tuning clips instead of 248; at 5 s it loses 10 of them, and 3 s makes it repeat
itself: "pick the big bolt pick the big bolt ..."). faster-whisper's ``transcribe`` always
pads to 30 s. The features and tokens are faster-whisper's (:mod:`modalities.asr.whisper_io`),
without faster-whisper installed.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.asr import SAMPLE_RATE, RecogniserError, Transcript
from modalities.asr.models import whisper_folder
from modalities.asr.nbest import Hypothesis, choose
from modalities.asr.vad import SileroVad, VadParams, utterances
from modalities.asr.whisper_io import LogMel, WhisperTokens
from modalities.cell import CellVocabulary
from modalities.speech import UtteranceParser

_WORD = re.compile(r"[a-z0-9']+")
WINDOW_S = 30.0  # Whisper's window (seconds): what it was trained on, and its encoder's limit
MAX_TOKENS = 448  # Whisper's decoder length, prompt included


@dataclass(frozen=True)
class WhisperParams:
    """Attributes:
    beam: the decoder's beam width (5: 4.5 points more intents right than greedy on
        held-out voices, for 6 % more time).
    threads: CPU threads for CTranslate2.
    compute_type: ``int8`` (fast on CPUs), ``float32``...
    context_s: the audio the encoder sees: the utterance zero-padded to this long, or the
        whole utterance when it is longer (seconds, at most Whisper's 30).
    rescue_margin: a lower hypothesis of the beam within this much mean log-probability per
        token of the first may be taken when the first is not the cell's language
        (:func:`modalities.asr.nbest.choose`; 0: only ties).
    """

    beam: int = 5
    threads: int = 2
    compute_type: str = "int8"
    context_s: float = 10.0
    rescue_margin: float = 0.1

    def __post_init__(self) -> None:
        if self.rescue_margin < 0:
            raise ValueError(f"WhisperParams.rescue_margin must be >= 0, got {self.rescue_margin}")
        if not 0 < self.context_s <= WINDOW_S:
            raise ValueError(f"WhisperParams.context_s must be in (0, {WINDOW_S}] seconds, got {self.context_s}")
        if self.beam < 1 or self.threads < 1:
            raise ValueError(f"WhisperParams.beam and threads must be at least 1, got {self.beam} and {self.threads}")


def vocabulary_prompt(cell: CellVocabulary) -> str:
    """Sentences that use every command, class, group and area of the cell once, as an
    operator would say them."""
    v = cell.vocabulary
    verbs = {c: ps[0] for c, ps in v.commands.items()}
    classes = [c.names[0] for c in cell.classes.values()]
    groups = [g.names[0] for g in cell.groups.values()]
    areas = [a.names[0] for a in cell.areas.values()]
    sentences = [f"{verbs['pick'].capitalize()} the {name}." for name in classes]
    sentences += [f"{verbs['give'].capitalize()} me a {name}." for name in groups]
    sentences += [f"{verbs['place'].capitalize()} it in the {name}." for name in areas]
    sentences += [f"{verbs['repeat'].capitalize()}.", f"{v.yes[0].capitalize()}.", f"{v.no[0].capitalize()}."]
    return " ".join([*sentences, *_stops(cell)])


def answer_prompt(cell: CellVocabulary) -> str:
    """Sentences of the answers the cell takes to a question: yes, no, each direction, each
    class, group and area said alone; no command but stop (said whatever was asked)."""
    v = cell.vocabulary
    names = [c.names[0] for c in cell.classes.values()] + [g.names[0] for g in cell.groups.values()]
    names += [a.names[0] for a in cell.areas.values()]
    sentences = [f"{v.yes[0].capitalize()}.", f"{v.no[0].capitalize()}."]
    sentences += [f"The {ps[-1]}." for ps in v.directions.values()]
    sentences += [f"The {name}." for name in names]
    return " ".join([*sentences, *_stops(cell)])


def _stops(cell: CellVocabulary) -> list[str]:
    """Every stop phrase, so that Whisper spells each as the cell does ("halt", not "hold")."""
    return [f"{phrase.capitalize()}." for phrase in cell.vocabulary.commands["stop"]]


class WhisperRecogniser:
    """The :class:`~modalities.asr.Recogniser` on CTranslate2's Whisper.

    Raises:
        RecogniserError: CTranslate2 is not installed, or the model folder cannot be read.
        ModelError: the default model or the VAD missing (``make models``).
    """

    def __init__(self, cell: CellVocabulary, model: Path | None = None, params: WhisperParams | None = None,
                 vad: VadParams | None = None) -> None:  # fmt: skip
        try:
            import ctranslate2
        except ImportError as e:
            raise RecogniserError(f"the whisper engine needs ctranslate2 (pip install ctranslate2): {e}") from e
        self.params = p = params or WhisperParams()
        folder = model or whisper_folder()
        try:
            self.model: Any = ctranslate2.models.Whisper(str(folder), device="cpu", compute_type=p.compute_type,
                                                         intra_threads=p.threads, inter_threads=1)  # fmt: skip
            self.tokenizer = t = WhisperTokens(folder / "tokenizer.json")
        except (RuntimeError, ValueError, OSError) as e:
            raise RecogniserError(f"{folder}: not a CTranslate2 Whisper model ({e})") from e
        self.features = LogMel(self.model.n_mels)
        self.vad, self.vad_params = SileroVad(), vad
        self.prompts = {False: vocabulary_prompt(cell), True: answer_prompt(cell)}
        self.parser = UtteranceParser(cell)
        self._suppress = t.suppressed
        self._starts = {answering: self._start(text) for answering, text in self.prompts.items()}
        self._frames = round(p.context_s * SAMPLE_RATE / self.features.hop_length)

    def _start(self, prompt: str) -> list[int]:
        """The decoder's first tokens: the prompt as earlier text (its last half-window of
        tokens at most, as Whisper was trained), then English, transcribe, no timestamps."""
        t = self.tokenizer
        earlier = t.encode(" " + prompt.strip())[-(MAX_TOKENS // 2 - 1) :]
        return [t.sot_prev, *earlier, *t.sot_sequence, t.no_timestamps]

    def decode(self, speech: NDArray[np.int16], answering: bool = False) -> tuple[str, float]:
        """Whisper's words for one utterance (lowercase, no punctuation) and their confidence."""
        import ctranslate2

        features = self.features(np.asarray(speech, np.float32) / 32768.0)
        frames = min(self.features.max_frames, max(self._frames, features.shape[-1]))
        padded = np.zeros((1, features.shape[0], frames), np.float32)  # as faster-whisper pads its 30 s
        padded[0, :, : min(frames, features.shape[-1])] = features[:, :frames]
        encoded = self.model.encode(ctranslate2.StorageView.from_array(padded))
        result = self.model.generate(
            encoded, [self._starts[answering]], beam_size=self.params.beam, num_hypotheses=self.params.beam,
            max_length=MAX_TOKENS, return_scores=True, return_no_speech_prob=True, suppress_blank=True,
            suppress_tokens=self._suppress,
        )[0]  # fmt: skip
        hypotheses = []
        for tokens, score in zip(result.sequences_ids, result.scores, strict=True):
            logprob = score * len(tokens)  # the score is the log-probability over the length
            text = " ".join(_WORD.findall(self.tokenizer.decode(tokens).lower()))
            hypotheses.append(Hypothesis(text, logprob, logprob / (len(tokens) + 1)))
        chosen = choose(hypotheses, self.parser, self.params.rescue_margin, answering)
        h = chosen.hypothesis
        if not h.text:
            return "", 0.0
        return h.text, chosen.confidence(math.exp(h.mean_logprob) * (1.0 - result.no_speech_prob))

    def recognise(self, audio: NDArray[np.int16], answering: bool = False) -> Transcript:
        parts = [self.decode(u, answering) for u in utterances(self.vad, audio, self.vad_params)]
        heard = [(text, c) for text, c in parts if text]
        if not heard:
            return Transcript("", 0.0, rejected=bool(parts))
        return Transcript(" ".join(t for t, _ in heard), min(c for _, c in heard))
