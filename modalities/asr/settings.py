"""``speech:`` in the cell file: which recogniser hears the operator, and how sure it must be."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from modalities.schema import Section
from modalities.settings import Choice, Keys, Number, Text

ENGINES = ("whisper", "sphinx")
SPEECH = Keys(
    "speech", "The speech recogniser and how sure it must be.",
    Choice("engine", "whisper", "`whisper`: Whisper tiny.en on CTranslate2 behind the Silero VAD; `sphinx`: "
           "pocketsphinx with the cell's grammar", choices=ENGINES),
    Text("model", None, "a folder with a CTranslate2 Whisper model of your own, relative to the cell file",
         shown="the tiny.en `make models` fetched"),
    Number("min_confidence", 0.6, "a motion command heard less sure than this is unsure (see "
           "`dialogue.confirm`)", min=0.0, max=1.0),
)  # fmt: skip


@dataclass(frozen=True)
class SpeechConfig:
    """Attributes:
    engine: ``whisper`` (Whisper tiny.en on CTranslate2, gated by the Silero VAD; the default) or
        ``sphinx`` (pocketsphinx with the cell's grammar).
    model: a folder holding a CTranslate2 Whisper model of the user's own (``model.bin``,
        ``config.json``, ``tokenizer.json``, ``vocabulary.txt``); None: the tiny.en that
        ``make models`` fetched.
    min_confidence: a motion command heard with a recogniser confidence below this (in
        [0, 1]) is unsure: asked back before anything moves (``dialogue.confirm``).
    """

    engine: str = SPEECH.default("engine")
    model: Path | None = None
    min_confidence: float = SPEECH.default("min_confidence")

    @staticmethod
    def from_section(s: Section, folder: Path) -> SpeechConfig:
        """Raises: ConfigError naming the file and the key (a ``model`` folder must exist)."""
        s.known(*SPEECH.names())
        engine = SPEECH.read(s, "engine")
        model = None
        if "model" in s:
            model = (folder / SPEECH.read(s, "model")).resolve()
            if not model.is_dir() or not (model / "model.bin").is_file():
                raise s.error("model", "a folder with a CTranslate2 Whisper model (model.bin, config.json, ...)",
                              str(model))  # fmt: skip
        return SpeechConfig(engine, model, SPEECH.read(s, "min_confidence"))
