"""Where a live run hears the operator: typed text, WAV files, or the microphone. Each runs on
a thread of its own and hands transcripts to ``hear``; ``ended`` is set when the source has
nothing more to say (end of input, last file)."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

import numpy as np

from modalities.asr import SAMPLE_RATE, AudioError, Recogniser
from modalities.asr.audio import FRAME, frame_energy_db, read_wav

Hear = Callable[[str], None]


class TextSource:
    """One utterance per line typed (or piped). A line ``sleep N`` waits N seconds (for piped
    scripts). ``on_line`` may take a line over first (the interactive simulated operator's
    ``@target``); it returns the text left to hear."""

    def __init__(self, hear: Hear, stream: TextIO | None = None, on_line: Callable[[str], str] | None = None):
        self.hear, self.stream, self.on_line = hear, stream or sys.stdin, on_line
        self.ended = threading.Event()

    def start(self) -> None:
        threading.Thread(target=self._run, name="text-speech", daemon=True).start()

    def _run(self) -> None:
        try:
            for line in self.stream:
                text = line.strip()
                if text.startswith("sleep "):
                    try:
                        time.sleep(float(text.split()[1]))
                    except ValueError:
                        print(f"text: {text!r}: expected sleep SECONDS", file=sys.stderr)
                    continue
                if self.on_line is not None:
                    text = self.on_line(text)
                if text:
                    self.hear(text)
        finally:
            self.ended.set()


class WavSource:
    """Recognises each file once, in order, at the start of the run."""

    def __init__(self, hear: Hear, recogniser: Recogniser, files: list[Path], gap_s: float = 0.0) -> None:
        """Every file is read here: one that is missing or not a WAV file is an AudioError
        before the run starts, not a dying thread during it."""
        self.audio = [read_wav(f) for f in files]
        self.hear, self.recogniser, self.files, self.gap_s = hear, recogniser, files, gap_s
        self.ended = threading.Event()

    def start(self) -> None:
        threading.Thread(target=self._run, name="wav-speech", daemon=True).start()

    def _run(self) -> None:
        try:
            for audio in self.audio:
                heard = self.recogniser.recognise(audio)
                if heard.text:
                    self.hear(heard.text)
                time.sleep(self.gap_s)
        finally:
            self.ended.set()


class MicSource:
    """The microphone (PortAudio through sounddevice): 10 ms frames, an utterance from the first
    frame ``start_db`` above the noise floor to ``end_s`` of quiet, recognised off the audio
    thread.

    Raises:
        AudioError: sounddevice or PortAudio missing, or no input device.
    """

    def __init__(self, hear: Hear, recogniser: Recogniser, device: str | int | None = None,
                 start_db: float = 12.0, end_s: float = 0.5, max_s: float = 8.0) -> None:  # fmt: skip
        try:
            import sounddevice
        except (ImportError, OSError) as e:
            raise AudioError(f"the microphone needs sounddevice and PortAudio (apt install libportaudio2): {e}") from e
        try:
            sounddevice.check_input_settings(device=device, channels=1, samplerate=SAMPLE_RATE, dtype="int16")
        except Exception as e:  # PortAudio's own errors
            raise AudioError(f"no usable microphone{f' {device!r}' if device is not None else ''}: {e}") from e
        self.sd, self.hear, self.recogniser, self.device = sounddevice, hear, recogniser, device
        self.start_db, self.end_frames, self.max_frames = start_db, round(end_s * 100), round(max_s * 100)
        self.ended = threading.Event()  # never set: the microphone does not end
        self._segments: list[np.ndarray] = []
        self._ready = threading.Condition()

    def start(self) -> None:
        threading.Thread(target=self._recognise, name="mic-recognise", daemon=True).start()
        threading.Thread(target=self._listen, name="mic-listen", daemon=True).start()

    def _listen(self) -> None:
        noise = 30.0
        current: list[np.ndarray] = []
        quiet = 0
        with self.sd.InputStream(device=self.device, channels=1, samplerate=SAMPLE_RATE, dtype="int16",
                                 blocksize=FRAME) as stream:  # fmt: skip
            while True:
                block, _ = stream.read(FRAME)
                block = block.reshape(-1)
                energy = float(frame_energy_db(block)[0])
                if not current:
                    noise = 0.99 * noise + 0.01 * energy if energy < noise + self.start_db else noise
                loud = energy > noise + self.start_db
                if loud or current:
                    current.append(block.copy())
                    quiet = 0 if loud else quiet + 1
                if current and (quiet >= self.end_frames or len(current) >= self.max_frames):
                    with self._ready:
                        self._segments.append(np.concatenate(current))
                        self._ready.notify()
                    current, quiet = [], 0

    def _recognise(self) -> None:
        while True:
            with self._ready:
                while not self._segments:
                    self._ready.wait()
                audio = self._segments.pop(0)
            heard = self.recogniser.recognise(audio)
            if heard.text:
                self.hear(heard.text)
