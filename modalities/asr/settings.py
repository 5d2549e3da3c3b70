"""``speech:`` in the cell file: which recogniser hears the operator, and how sure it must be."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from modalities.schema import Section

ENGINES = ("whisper", "sphinx")


@dataclass(frozen=True)
class SpeechConfig:
    """Attributes:
    engine: ``whisper`` (faster-whisper on tiny.en, gated by the Silero VAD; the default) or
        ``sphinx`` (pocketsphinx with the cell's grammar).
    model: a folder holding a CTranslate2 Whisper model of the user's own (``model.bin``,
        ``config.json``, ``tokenizer.json``, ``vocabulary.txt``); None: the tiny.en that
        ``make models`` fetched.
    min_confidence: a motion command heard with a recogniser confidence below this (in
        [0, 1]) is unsure: asked back before anything moves (``dialogue.confirm``).
    """

    engine: str = "whisper"
    model: Path | None = None
    min_confidence: float = 0.6

    @staticmethod
    def from_section(s: Section, folder: Path) -> SpeechConfig:
        """Raises: ConfigError naming the file and the key (a ``model`` folder must exist)."""
        engine = s.text("engine", "whisper", choices=ENGINES)
        model = None
        if "model" in s:
            model = (folder / s.text("model")).resolve()
            if not model.is_dir() or not (model / "model.bin").is_file():
                raise s.error("model", "a folder with a CTranslate2 Whisper model (model.bin, config.json, ...)",
                              str(model))  # fmt: skip
        config = SpeechConfig(engine, model, s.number("min_confidence", 0.6, min=0.0, max=1.0))
        s.done()
        return config
