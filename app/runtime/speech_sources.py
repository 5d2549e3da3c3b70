"""Where a live run hears the operator: typed text, WAV files, or the microphone. Each runs on
a thread of its own and hands transcripts to ``hear`` (with the recogniser's confidence, or
None for typed text); ``ended`` is set when the source has nothing more to say (end of
input, last file). ``close(timeout)`` shuts a source down in order: no new decode starts,
and it returns once the one under way has finished (True), so that the recogniser's native
threads are done before its model is freed at exit (a decode still running when the
interpreter tears down crashes the process).

Audio sources run the stop detector (:class:`~modalities.asr.stop.StopSpotter`) beside the
recogniser: a stop word it spots is handed on at once, before the recogniser has finished
(or even started) on the utterance; the recogniser's transcript follows unless it says that
stop again."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from modalities.asr import AudioError, Recogniser, Transcript
from modalities.asr.audio import read_wav
from modalities.asr.stop import SpottedStop, StopSpotter
from modalities.asr.vad import CHUNK, Cut, Segmenter, SileroVad, VadParams

Hear = Callable[[str, float | None], object]
Answering = Callable[[], bool]  # whether the cell waits for an answer now (its last line asked something)


def _never() -> bool:
    return False


class TextSource:
    """One utterance per line typed (or piped). A line ``sleep N`` waits N seconds (for piped
    scripts). ``on_line`` may take a line over first (the interactive simulated operator's
    ``@target``); it returns the text left to hear."""

    def __init__(self, hear: Hear, stream: TextIO | None = None, on_line: Callable[[str], str] | None = None):
        self.hear, self.stream, self.on_line = hear, stream or sys.stdin, on_line
        self.ended = threading.Event()

    def start(self) -> None:
        threading.Thread(target=self._run, name="text-speech", daemon=True).start()

    def close(self, timeout: float) -> bool:
        """Nothing native runs here (a line read waits in Python): closed at once."""
        return True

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
                    self.hear(text, None)
        finally:
            self.ended.set()


class WavSource:
    """Recognises each file once, in order, at the start of the run; a file in which the stop
    detector spots a stop word gives that word first."""

    def __init__(self, hear: Hear, recogniser: Recogniser, files: list[Path], gap_s: float = 0.0,
                 stops: StopSpotter | None = None, answering: Answering = _never,
                 on_stop: Hear | None = None) -> None:  # fmt: skip
        """Every file is read here: one that is missing or not a WAV file is an AudioError
        before the run starts, not a dying thread during it. ``answering`` is asked before
        each file is recognised; ``on_stop`` hears the stop detector's words (default: ``hear``)."""
        self.audio = [read_wav(f) for f in files]
        self.hear, self.recogniser, self.files, self.gap_s, self.stops = hear, recogniser, files, gap_s, stops
        self.answering, self.on_stop = answering, on_stop or hear
        self.ended = threading.Event()
        self.stopping = threading.Event()
        self._started = False

    def start(self) -> None:
        self._started = True
        threading.Thread(target=self._run, name="wav-speech", daemon=True).start()

    def close(self, timeout: float) -> bool:
        """No next file is decoded; True once the decode under way (if any) has finished."""
        self.stopping.set()
        return not self._started or self.ended.wait(timeout)

    def _run(self) -> None:
        try:
            for audio in self.audio:
                if self.stopping.is_set():
                    return
                spotted = self.stops.spot(audio) if self.stops is not None else []
                if spotted:
                    self.on_stop(spotted[0].word, None)
                if self.stopping.is_set():
                    return
                heard = self.recogniser.recognise(audio, self.answering())
                if heard.text and not said_again(heard.text, spotted):
                    self.hear(heard.text, heard.confidence)
                if self.stopping.wait(self.gap_s):
                    return
        finally:
            self.ended.set()


class MicSource:
    """The microphone (PortAudio through sounddevice), in 32 ms blocks: each block goes to the
    stop detector first (a stop word is handed on within a block of its end), then to the Silero
    VAD, which cuts utterances (with the audio from just before the detected start); those
    are recognised off the audio thread, every one in order: none is dropped when the
    recogniser falls behind, since it may hold a stop the detector missed (a stop still
    overtakes the commands queued before it, and of a burst of commands only the latest waits
    for the running task, see :class:`~trees.commands.CommandQueue`).

    The recogniser starts on an utterance while its end is still being confirmed: on the
    VAD's draft (:class:`~modalities.asr.vad.Cut`, cut once ``after_s`` of quiet follows the
    speech), when nothing else waits. When the final cut holds the same samples (no speech
    resumed) and the cell still asks the same, the draft's transcript is the utterance's:
    the same samples decoded the same way, only sooner; otherwise the final cut is decoded
    anew. ``drafts=False`` waits for the final cut.

    Raises:
        AudioError: sounddevice or PortAudio missing, or no input device.
    """

    BEHIND = 3  # more utterances than this waiting for the recogniser is said on stderr

    def __init__(self, hear: Hear, recogniser: Recogniser, device: str | int | None = None,
                 stops: StopSpotter | None = None, vad: VadParams | None = None,
                 sounddevice: Any = None, answering: Answering = _never, drafts: bool = True,
                 on_stop: Hear | None = None) -> None:  # fmt: skip
        """``sounddevice``: the audio module (default: the sounddevice package; tests give a
        stand-in and feed :meth:`take` themselves). ``answering`` is asked as each
        utterance ends (what the cell had asked by then is what it answers); ``on_stop``
        hears the stop detector's words (default: ``hear``)."""
        if sounddevice is None:
            try:
                import sounddevice as default
            except (ImportError, OSError) as e:
                raise AudioError(
                    f"the microphone needs sounddevice and PortAudio (apt install libportaudio2): {e}"
                ) from e
            sounddevice = default
        try:
            sounddevice.check_input_settings(device=device, channels=1, samplerate=16000, dtype="int16")
        except Exception as e:  # PortAudio's own errors
            raise AudioError(f"no usable microphone{f' {device!r}' if device is not None else ''}: {e}") from e
        self.sd, self.hear, self.recogniser, self.device, self.stops = sounddevice, hear, recogniser, device, stops
        self.answering, self.on_stop = answering, on_stop or hear
        self.segmenter = Segmenter(SileroVad(), vad, drafts=drafts)
        self.ended = threading.Event()  # never set: the microphone does not end
        self.stopping = threading.Event()
        self._threads: list[threading.Thread] = []
        self._segments: list[tuple[Cut, list[SpottedStop], bool]] = []
        self._ready = threading.Condition()
        self._spotted: list[SpottedStop] = []  # stops spotted in the utterance being cut
        self._draft: tuple[Cut, bool, Transcript] | None = None  # the latest draft decoded, as it was asked

    def start(self) -> None:
        self._threads = [threading.Thread(target=self._recognise, name="mic-recognise", daemon=True),
                         threading.Thread(target=self._listen, name="mic-listen", daemon=True)]  # fmt: skip
        for thread in self._threads:
            thread.start()

    def close(self, timeout: float) -> bool:
        """The microphone stream is closed and no next utterance is decoded; True once the
        decode under way (if any) has finished."""
        self.stopping.set()
        with self._ready:
            self._ready.notify_all()
        deadline = time.monotonic() + timeout
        for thread in self._threads:
            thread.join(max(0.0, deadline - time.monotonic()))
        return not any(t.is_alive() for t in self._threads)

    def take(self, block: np.ndarray) -> None:
        """One block of 16 kHz samples from the microphone (the audio thread's step)."""
        if self.stops is not None:
            spotted = self.stops.feed(block)
            if spotted:
                self._spotted += spotted
                self.on_stop(spotted[0].word, None)
        for cut in self.segmenter.feed(block):
            with self._ready:
                self._segments.append((cut, self._spotted if cut.final else [], self.answering()))
                if cut.final:
                    self._spotted = []
                if len(self._segments) > self.BEHIND:
                    print(
                        f"mic: the recogniser is {len(self._segments)} utterances behind", file=sys.stderr, flush=True
                    )
                self._ready.notify()

    def _listen(self) -> None:
        with self.sd.InputStream(device=self.device, channels=1, samplerate=16000, dtype="int16",
                                 blocksize=CHUNK) as stream:  # fmt: skip
            while not self.stopping.is_set():
                block, _ = stream.read(CHUNK)
                self.take(block.reshape(-1))

    def _recognise(self) -> None:
        while not self.stopping.is_set():
            self.recognise_next()

    def recognise_next(self) -> None:
        """Waits for the next utterance's final cut, recognises it and hands the transcript on
        (unless it says again a stop the detector handed on already); returns without one once
        the source is closing. A draft on the way is decoded if nothing waits behind it, and
        its transcript taken when the final cut holds the same samples, asked the same."""
        while True:
            with self._ready:
                while not self._segments:
                    if self.stopping.is_set():
                        return
                    self._ready.wait(0.5)
                cut, spotted, answering = self._segments.pop(0)
                behind = bool(self._segments)
            if cut.final:
                break
            if not behind:  # a draft is worth decoding only while nothing else waits
                self._draft = (cut, answering, self.recogniser.recognise(cut.audio, answering))
        draft, self._draft = self._draft, None
        if draft is not None and draft[1] == answering and np.array_equal(draft[0].audio, cut.audio):
            heard = draft[2]
        else:
            heard = self.recogniser.recognise(cut.audio, answering)
        if heard.text and not said_again(heard.text, spotted):
            self.hear(heard.text, heard.confidence)


def said_again(text: str, spotted: list[SpottedStop]) -> bool:
    """Whether a transcript says a stop word the stop detector already handed on (it is not
    handed on twice; a transcript that says something else is: a false stop must not eat a
    command)."""
    words = set(text.lower().split())
    return any(s.word in words for s in spotted)
