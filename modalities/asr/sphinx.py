"""Offline speech recognition with pocketsphinx (its wheel ships the US English acoustic
model and dictionary) and a grammar of the cell's phrases.

Per utterance: the speech part is cut out by energy (silence gives no transcript), with half a
second of what is around it, and decoded against the grammar, where a silence word takes the
pauses before and after the words (pocketsphinx's own filler words, switched on, swallow
short commands); a best path whose posterior probability is below ``min_confidence`` is
rejected, so that doubtful speech gives no command rather than a wrong one.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.asr import RecogniserError, Transcript
from modalities.asr.audio import speech_segment
from modalities.asr.grammar import SILENCE, jsgf, words
from modalities.cell import CellVocabulary


@dataclass(frozen=True)
class SphinxParams:
    """Decoder settings, tuned on synthetic speech (``python -m app bench asr``).

    Attributes:
        beam, wbeam: pocketsphinx's HMM and word beams (narrower: faster, more errors).
        min_confidence: below this posterior probability the transcript is rejected.
        margin_s, range_db, floor_db: the energy cut of the speech part (see
            :func:`~modalities.asr.audio.speech_segment`).
    """

    beam: float = 1e-30
    wbeam: float = 1e-20
    min_confidence: float = 0.01
    margin_s: float = 0.5
    range_db: float = 35.0
    floor_db: float = 40.0


def sphinx_model() -> tuple[str, str]:
    try:
        from pocketsphinx import get_model_path
    except ImportError as e:
        raise RecogniserError("speech recognition needs pocketsphinx (pip install pocketsphinx)") from e
    m = get_model_path()
    en = os.path.join(m, "en-us")
    return os.path.join(en, "en-us"), os.path.join(en, "cmudict-en-us.dict")


def pronounceable(dictionary: str) -> set[str]:
    with open(dictionary, encoding="utf-8") as f:
        return {line.split(maxsplit=1)[0].split("(")[0] for line in f if line.strip()}


class SphinxRecogniser:
    """The :class:`~modalities.asr.Recogniser` on pocketsphinx and the cell's grammar.

    Raises:
        RecogniserError: pocketsphinx is missing, or a word of the cell's vocabulary has no
            pronunciation in the dictionary (named, so that it can be respelled).
    """

    def __init__(self, cell: CellVocabulary, params: SphinxParams | None = None) -> None:
        from pocketsphinx import Decoder

        self.params = p = params or SphinxParams()
        hmm, dictionary = sphinx_model()
        missing = sorted(words(cell) - pronounceable(dictionary))
        if missing:
            raise RecogniserError(f"{cell.source}: no pronunciation for {', '.join(missing)} in {dictionary}; "
                                  "respell them in the vocabulary")  # fmt: skip
        common: dict[str, Any] = {"hmm": hmm, "dict": dictionary, "samprate": 16000, "logfn": os.devnull,
                                  "beam": p.beam, "wbeam": p.wbeam, "dither": True}  # fmt: skip
        self.grammar = jsgf(cell)
        self.decoder = Decoder(**common, fsgusefiller=False)
        self.decoder.add_word(SILENCE, "SIL", True)
        self.decoder.add_jsgf_string("cell", self.grammar)
        self.decoder.activate_search("cell")

    def decode(self, speech: NDArray[np.int16]) -> tuple[str, float]:
        """The grammar's best path through ``speech`` and its posterior probability."""
        self.decoder.start_utt()
        self.decoder.process_raw(np.ascontiguousarray(speech, dtype="<i2").tobytes(), full_utt=True)
        self.decoder.end_utt()
        hyp = self.decoder.hyp()
        if hyp is None:
            return "", 0.0
        return " ".join(w for w in hyp.hypstr.split() if w != SILENCE), float(hyp.prob)

    def recognise(self, audio: NDArray[np.int16], answering: bool = False) -> Transcript:
        """``answering`` changes nothing: the one grammar takes an answer (a thing alone, yes,
        no) as it takes a command, and a command verb is only heard where said."""
        p = self.params
        speech = speech_segment(audio, p.floor_db, p.range_db, p.margin_s)
        if speech is None:
            return Transcript("", 0.0)
        text, probability = self.decode(speech)
        if not text or probability < p.min_confidence:
            return Transcript("", probability, rejected=True)
        return Transcript(text, probability)
