"""Speech in: the recogniser port (:class:`Recogniser`) and audio helpers. The transcript is
then parsed by :class:`modalities.speech.UtteranceParser`.

Implementations (:func:`modalities.asr.engines.recogniser` by name): :mod:`modalities.asr.whisper`
(Whisper tiny.en on CTranslate2, gated by the Silero VAD, :mod:`modalities.asr.vad`) and
:mod:`modalities.asr.sphinx` (pocketsphinx with a grammar generated from the cell's
vocabulary), both offline; typed text (``app``), the ROS topic. The stop detector
(:mod:`modalities.asr.stop`) listens beside whichever recogniser runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from modalities.errors import AudioError as AudioError
from modalities.errors import RecogniserError as RecogniserError

SAMPLE_RATE = 16000


@dataclass(frozen=True)
class Transcript:
    """What a recogniser heard in one utterance.

    Attributes:
        text: the words, lowercase; empty when nothing in the cell's language was heard.
        confidence: in [0, 1]; how sure the recogniser is that ``text`` was said.
        rejected: True when speech was heard but it was not a phrase of the cell (then
            ``text`` is empty and no command follows).
    """

    text: str
    confidence: float
    rejected: bool = False


class Recogniser(Protocol):
    def recognise(self, audio: NDArray[np.int16], answering: bool = False) -> Transcript:
        """One utterance of 16 kHz mono 16-bit audio; ``answering``: the cell has just asked
        the operator something (a question, or to name what they mean), so an answer (yes,
        no, a direction, a thing said alone) is what to expect."""
        ...
