"""Offline speech recognition with Whisper (faster-whisper on CTranslate2; tiny.en by
default, see :mod:`modalities.asr.models`), gated by the Silero VAD and primed with the
cell's vocabulary.

Per recording: the VAD cuts out the utterances (none: no transcript, so that noise and
typing never reach Whisper, which otherwise repeats its prompt on them); each is decoded
with an initial prompt made of the cell's own phrases ("Pick up the big bolt. Put it in the
left area. ..."), which makes Whisper spell them as the cell does. When the cell has just
asked something (``answering``) the prompt is the answers instead ("Yes. No. The left one.
The big bolt. ..."): a command prompt made Whisper write "the pipe", said to "which
item?", as "pick the pipe", a new command (issue 23). Free text comes out: the
parser (:class:`~modalities.speech.UtteranceParser`) maps it onto the cell's phrases or
refuses it. The confidence is the geometric mean of the tokens' probabilities times the
probability that there was speech at all.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.asr import RecogniserError, Transcript
from modalities.asr.models import whisper_folder
from modalities.asr.vad import SileroVad, VadParams, utterances
from modalities.cell import CellVocabulary

_WORD = re.compile(r"[a-z0-9']+")


@dataclass(frozen=True)
class WhisperParams:
    """Attributes:
    beam: the decoder's beam width (5: 4.5 points more intents right than greedy on
        held-out voices, for 6 % more time).
    threads: CPU threads for CTranslate2.
    compute_type: ``int8`` (fast on CPUs), ``float32``...
    """

    beam: int = 5
    threads: int = 2
    compute_type: str = "int8"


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
    """The :class:`~modalities.asr.Recogniser` on faster-whisper.

    Raises:
        RecogniserError: faster-whisper is not installed, or the model folder cannot be read.
        ModelError: the default model or the VAD missing (``make models``).
    """

    def __init__(self, cell: CellVocabulary, model: Path | None = None, params: WhisperParams | None = None,
                 vad: VadParams | None = None) -> None:  # fmt: skip
        try:
            from faster_whisper import WhisperModel
        except ImportError as e:
            raise RecogniserError(f"the whisper engine needs faster-whisper (pip install faster-whisper): {e}") from e
        self.params = p = params or WhisperParams()
        folder = model or whisper_folder()
        try:
            self.model: Any = WhisperModel(str(folder), device="cpu", compute_type=p.compute_type,
                                           cpu_threads=p.threads)  # fmt: skip
        except (RuntimeError, ValueError, OSError) as e:
            raise RecogniserError(f"{folder}: not a CTranslate2 Whisper model ({e})") from e
        self.vad, self.vad_params = SileroVad(), vad
        self.prompts = {False: vocabulary_prompt(cell), True: answer_prompt(cell)}

    def decode(self, speech: NDArray[np.int16], answering: bool = False) -> tuple[str, float]:
        """Whisper's words for one utterance (lowercase, no punctuation) and their confidence."""
        segments, _ = self.model.transcribe(
            np.asarray(speech, np.float32) / 32768.0, language="en", beam_size=self.params.beam,
            temperature=[0.0], initial_prompt=self.prompts[answering], condition_on_previous_text=False,
            without_timestamps=True, vad_filter=False,
        )  # fmt: skip
        words: list[str] = []
        confidence = 1.0
        for segment in segments:
            words += _WORD.findall(segment.text.lower())
            confidence = min(confidence, math.exp(segment.avg_logprob) * (1.0 - segment.no_speech_prob))
        return " ".join(words), (confidence if words else 0.0)

    def recognise(self, audio: NDArray[np.int16], answering: bool = False) -> Transcript:
        parts = [self.decode(u, answering) for u in utterances(self.vad, audio, self.vad_params)]
        heard = [(text, c) for text, c in parts if text]
        if not heard:
            return Transcript("", 0.0, rejected=bool(parts))
        return Transcript(" ".join(t for t, _ in heard), min(c for _, c in heard))
