"""A microphone that plays a recording: sounddevice's input interface (the part
:class:`~app.runtime.speech_sources.MicSource` uses), giving each block of a recording when a
real microphone would have it, then the quiet of an empty room. The microphone path runs
whole on it, threads and all, as it runs on a device: `python -m app bench asr` times it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.asr import SAMPLE_RATE


class RecordedMicrophone:
    """Stands in for the ``sounddevice`` module.

    Args:
        audio: 16 kHz mono samples, said from the moment the stream opens.
        clock: seconds, monotonic (the pace: a block is given once the clock has passed its
            end); ``sleep``: waits that long.
    """

    def __init__(self, audio: NDArray[np.int16], clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], object] = time.sleep) -> None:  # fmt: skip
        self.audio = np.asarray(audio, np.int16).reshape(-1)
        self.clock, self.sleep = clock, sleep
        self.opened_at: float | None = None  # the clock when the stream opened (sample 0 was said)
        self.opened = threading.Event()

    def check_input_settings(self, device: Any = None, channels: int = 1, samplerate: int = SAMPLE_RATE,
                             dtype: str = "int16") -> None:  # fmt: skip
        """What sounddevice checks, refused the way it refuses: only what the recording is."""
        if device is not None or channels != 1 or samplerate != SAMPLE_RATE or dtype != "int16":
            raise ValueError(f"a recorded microphone gives 1 channel of int16 at {SAMPLE_RATE} Hz, "
                             f"not device {device!r}, {channels} channels, {dtype} at {samplerate} Hz")  # fmt: skip

    def InputStream(self, **settings: Any) -> _Stream:  # noqa: N802 (sounddevice's name)
        self.check_input_settings(settings.get("device"), settings.get("channels", 1),
                                  settings.get("samplerate", SAMPLE_RATE), settings.get("dtype", "int16"))  # fmt: skip
        return _Stream(self)


class _Stream:
    def __init__(self, mic: RecordedMicrophone) -> None:
        self.mic, self.position = mic, 0

    def __enter__(self) -> _Stream:
        self.mic.opened_at = self.mic.clock()
        self.mic.opened.set()
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def read(self, frames: int) -> tuple[NDArray[np.int16], bool]:
        """The next ``frames`` samples (frames x 1, as sounddevice gives them) once they have
        been said; not overflowed."""
        mic, start = self.mic, self.position
        assert mic.opened_at is not None
        self.position += frames
        wait = mic.opened_at + self.position / SAMPLE_RATE - mic.clock()
        if wait > 0:
            mic.sleep(wait)
        block = np.zeros(frames, np.int16)
        said = mic.audio[start : start + frames]
        block[: len(said)] = said
        return block.reshape(-1, 1), False
