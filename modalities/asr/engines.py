"""The recognisers behind the :class:`~modalities.asr.Recogniser` port, by name."""

from __future__ import annotations

from pathlib import Path

from modalities.asr import Recogniser
from modalities.asr.settings import ENGINES
from modalities.cell import CellVocabulary


def recogniser(cell: CellVocabulary, engine: str, model: Path | None = None) -> Recogniser:
    """``engine`` (``whisper`` or ``sphinx``) for ``cell``; ``model``: a Whisper model folder
    of the user's own (None: the tiny.en that ``make models`` fetched).

    Raises:
        ValueError: an engine with another name.
        RecogniserError, ModelError: the engine cannot start (named, with what to do).
    """
    if engine == "whisper":
        from modalities.asr.whisper import WhisperRecogniser

        return WhisperRecogniser(cell, model)
    if engine == "sphinx":
        from modalities.asr.sphinx import SphinxRecogniser

        return SphinxRecogniser(cell)
    raise ValueError(f"speech engine {engine!r}: expected one of {', '.join(ENGINES)}")
