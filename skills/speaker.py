"""Speech out: a queue of lines, spoken one after another by a voice, never blocking a tick.

``say`` queues a line and records it in the event log at once (so "everything the operator
hears is logged" holds even when the voice is slow); ``poll`` (once a tick) starts the next
line when the voice is free, dropping lines that went stale in the queue (logged as
``unsaid``); ``stop`` empties the queue and silences the voice at once. A prompt (``prompt``:
a line asking the operator to act, "I see: ... Which item should be picked?") is over when
the next line is said: dropped if it still waits, cut short (logged as ``cut``) if it is
being spoken.

Voices: :class:`ConsoleVoice` (prints, takes the time speaking would take on the clock),
:class:`EspeakVoice` (espeak-ng, to the audio device or, when there is none, to WAV files),
:class:`Pyttsx3Voice` (pyttsx3: the platform's speech engine, to the device or to WAV files).
"""

from __future__ import annotations

import shutil
import subprocess
from collections import deque
from pathlib import Path
from typing import Protocol, TextIO

from skills.clock import Clock
from skills.events import EventLog

SECONDS_PER_CHARACTER = 0.065  # about 150 words a minute
STALE_AFTER_S = 4.0  # a queued line older than this when its turn comes is dropped (unless it is the newest)


class Voice(Protocol):
    def start(self, text: str) -> None: ...
    def speaking(self) -> bool: ...
    def interrupt(self) -> None: ...


class ConsoleVoice:
    """Prints each line; it is "speaking" for as long as saying it would take."""

    def __init__(self, clock: Clock, out: TextIO | None = None, prefix: str = "  robot says: ") -> None:
        self.clock = clock
        self.out = out
        self.prefix = prefix
        self._until = -1.0

    def start(self, text: str) -> None:
        if self.out is not None:
            print(f"{self.prefix}{text}", file=self.out, flush=True)
        self._until = self.clock() + SECONDS_PER_CHARACTER * len(text)

    def speaking(self) -> bool:
        return self.clock() < self._until

    def interrupt(self) -> None:
        self._until = -1.0


class WavFiles:
    """The numbered WAV files a voice writes when there is no sound device (``001.wav``...),
    with ``index.tsv`` beside them: each file and the line it says."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.index = self.folder / "index.tsv"
        self.index.write_text("file\tsays\n", encoding="utf-8")
        self.count = 0

    def next(self, text: str) -> Path:
        """The file for ``text``, listed in the index."""
        self.count += 1
        path = self.folder / f"{self.count:03d}.wav"
        with self.index.open("a", encoding="utf-8") as f:
            f.write(f"{path.name}\t{' '.join(text.split())}\n")
        return path


class EspeakVoice:
    """espeak-ng in a child process (never waited for). With ``wav_dir`` it writes each line
    to a numbered WAV file instead of the audio device (a machine without sound)."""

    def __init__(self, wav_dir: str | Path | None = None, voice: str = "en-us", words_per_minute: int = 160) -> None:
        self.binary = shutil.which("espeak-ng")
        if self.binary is None:
            raise FileNotFoundError("espeak-ng is not installed (Debian package espeak-ng)")
        self.wav_dir = Path(wav_dir) if wav_dir is not None else None
        self._files = WavFiles(self.wav_dir) if self.wav_dir is not None else None
        self.voice = voice
        self.words_per_minute = words_per_minute
        self._process: subprocess.Popen[bytes] | None = None

    def start(self, text: str) -> None:
        assert self.binary is not None
        args = [self.binary, "-v", self.voice, "-s", str(self.words_per_minute)]
        if self._files is not None:
            args += ["-w", str(self._files.next(text))]
        self._process = subprocess.Popen([*args, "--", text], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def speaking(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def interrupt(self) -> None:
        if self.speaking():
            assert self._process is not None
            self._process.terminate()


class Pyttsx3Voice:
    """pyttsx3 (espeak on Linux, SAPI5 on Windows, NSSpeech on macOS) on a worker thread of its
    own, since pyttsx3 blocks while it speaks. With ``wav_dir`` each line goes to a numbered
    WAV file. ``interrupt`` stops the line being spoken."""

    def __init__(self, wav_dir: str | Path | None = None, words_per_minute: int = 160) -> None:
        import queue
        import threading

        try:
            import pyttsx3  # noqa: F401  (imported here so that a missing engine fails at once)
        except ImportError as e:
            raise FileNotFoundError("pyttsx3 is not installed (pip install pyttsx3)") from e
        self.wav_dir = Path(wav_dir) if wav_dir is not None else None
        self._files = WavFiles(self.wav_dir) if self.wav_dir is not None else None
        self.words_per_minute = words_per_minute
        self._lines: queue.Queue[str] = queue.Queue()
        self._busy = threading.Event()
        self._ready = threading.Event()
        self._engine: object | None = None
        self._error: BaseException | None = None
        threading.Thread(target=self._work, name="pyttsx3-voice", daemon=True).start()
        self._ready.wait(10.0)
        if self._error is not None:
            raise FileNotFoundError(f"pyttsx3 could not start a speech engine: {self._error}")

    def _work(self) -> None:
        import pyttsx3

        try:
            engine = pyttsx3.init()
            engine.setProperty("rate", self.words_per_minute)
        except Exception as e:  # the engine's own errors (no driver, no library)
            self._error = e
            self._ready.set()
            return
        self._engine = engine
        self._ready.set()
        while True:
            text = self._lines.get()
            try:
                if self._files is not None:
                    engine.save_to_file(text, str(self._files.next(text)))
                else:
                    engine.say(text)
                engine.runAndWait()
            finally:
                self._busy.clear()

    def start(self, text: str) -> None:
        self._busy.set()
        self._lines.put(text)

    def speaking(self) -> bool:
        return self._busy.is_set()

    def interrupt(self) -> None:
        engine = self._engine
        if engine is not None and self.speaking():
            engine.stop()  # type: ignore[attr-defined]


class Speaker:
    """The queue in front of a voice.

    A line that has waited longer than ``stale_after_s`` when the voice comes free is dropped
    (and logged as ``unsaid``), unless it is the newest: a backlog never makes the operator
    listen to what no longer holds, and the answer to the latest command is always heard. A
    question (:meth:`ask`) is never dropped: the lines waiting before it are (they are old
    news once the cell asks something), and it is said next. A prompt (:meth:`prompt`) is
    dropped, or cut short while it is spoken, by the next line said: what the cell says
    after asking the operator to act is its answer to what they did (pointed, named it, said
    something else), and a long prompt (the list of what is seen takes ten seconds) would
    hold it back. An announcement (:meth:`announce`: "Picking the big bolt.", said as the motion
    starts) is said at once: the lines waiting before it are dropped and a plain line or prompt
    being spoken is cut short, so that a line describing a motion is heard before or while it
    happens, never after it (a question, waiting or spoken, is left alone).

    ``expects_answer`` is True from a question or prompt until the next plain line: what the
    operator says meanwhile is decoded as an answer (``Recogniser.recognise(answering=...)``).
    """

    def __init__(self, voice: Voice, events: EventLog, stale_after_s: float = STALE_AFTER_S) -> None:
        if not stale_after_s > 0:
            raise ValueError(f"stale_after_s must be positive, got {stale_after_s}")
        self.voice = voice
        self.events = events
        self.stale_after_s = stale_after_s
        self.queue: deque[tuple[float, str, str]] = deque()  # (when it was said, the line, its kind)
        self.last: str | None = None
        self._prompting: str | None = None  # the prompt the voice is saying, if it says one
        self._speaking: str | None = None  # the line the voice was last given, and its kind
        self._speaking_kind = "line"
        self.expects_answer = False  # the last line asked the operator something (read by the recogniser)

    def say(self, text: str) -> None:
        self._line(text, "line")

    def prompt(self, text: str) -> None:
        """A line asking the operator to act: cut short by the next line said while it is spoken."""
        self._line(text, "prompt")

    def ask(self, text: str) -> None:
        """A question: said next, never dropped; the lines still waiting are dropped."""
        self._line(text, "question")

    def announce(self, text: str) -> None:
        """A line describing the motion that starts now: said at once (see the class)."""
        self._line(text, "announce")

    def _line(self, text: str, kind: str) -> None:
        """``text`` said: logged, and queued after dropping what it makes old news (a question:
        every line waiting; any line: a prompt, waiting or being spoken). What reaches the
        voice is printable: a control character (in an echoed transcript) is a space."""
        text = printable(text)
        event = self.events.record("said", text=text)
        self.last = text
        self.expects_answer = kind != "line"
        for said_at, waiting, waiting_kind in list(self.queue):
            if waiting_kind == "prompt" or (kind in ("question", "announce") and waiting_kind != "question"):
                self.queue.remove((said_at, waiting, waiting_kind))
                self.events.record("unsaid", text=waiting, waited_s=round(event.t - said_at, 3))
        cut = self._prompting if kind != "announce" else self._speaking if self._speaking_kind != "question" else None
        if cut is not None and self.voice.speaking():
            self.voice.interrupt()
            self.events.record("cut", text=cut)
        self._prompting = None
        self.queue.append((event.t, text, kind))
        self.poll()

    def poll(self) -> None:
        if not self.queue or self.voice.speaking():
            return
        now = self.events.clock()
        while len(self.queue) > 1 and self.queue[0][2] != "question" and now - self.queue[0][0] > self.stale_after_s:
            said_at, text, _ = self.queue.popleft()
            self.events.record("unsaid", text=text, waited_s=round(now - said_at, 3))
        _, text, kind = self.queue.popleft()
        self._prompting = text if kind == "prompt" else None
        self._speaking, self._speaking_kind = text, kind
        self.voice.start(text)

    @property
    def busy(self) -> bool:
        return bool(self.queue) or self.voice.speaking()

    def stop(self) -> None:
        """Silence at once: drop what is queued and interrupt the line being spoken."""
        self.queue.clear()
        self._prompting = None
        self.expects_answer = False
        self.voice.interrupt()


def printable(text: str) -> str:
    """``text`` on one line of printable characters (others become spaces, runs of spaces one)."""
    if text.isprintable():
        return text
    return " ".join("".join(c if c.isprintable() else " " for c in text).split())
