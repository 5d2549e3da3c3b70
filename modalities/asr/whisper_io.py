"""What Whisper reads and writes around CTranslate2: the log-Mel features of 16 kHz audio,
and the tokenizer's special and suppressed tokens (English-only models such as tiny.en).

These are OpenAI Whisper's definitions (``whisper/audio.py``, ``whisper/tokenizer.py``) as
faster-whisper 1.2.1 computes them; the tests hold both to faster-whisper's own output, the
reference (pyproject's ``dev`` extra). A cell does not install faster-whisper: the rest of it
(PyAV's FFmpeg, huggingface_hub) is 165 MB that decodes and downloads nothing a cell needs.
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

SAMPLE_RATE = 16000  # Hz, what Whisper hears
N_FFT = 400  # samples per STFT window (25 ms)
HOP = 160  # samples between frames (10 ms)
N_MELS = 80  # tiny ... large-v2
WINDOW_S = 30  # Whisper's window (seconds)


def mel_filters(n_mels: int = N_MELS, rate: int = SAMPLE_RATE, n_fft: int = N_FFT) -> NDArray[np.float32]:
    """Triangular filters on the Slaney mel scale (linear to 1 kHz, logarithmic above),
    area-normalised, from 0 Hz to Nyquist: ``(n_mels, n_fft // 2 + 1)``."""
    fft_hz = np.fft.rfftfreq(n=n_fft, d=1.0 / rate)
    mels = np.linspace(0.0, 45.245640471924965, n_mels + 2)  # 0 .. the mel of 8 kHz
    hz = 200.0 / 3 * mels
    log = mels >= 15.0  # 1 kHz, in mels
    hz[log] = 1000.0 * np.exp(np.log(6.4) / 27.0 * (mels[log] - 15.0))
    ramps = hz[:, None] - fft_hz[None, :]
    lower = -ramps[:-2] / np.diff(hz)[:-1, None]
    upper = ramps[2:] / np.diff(hz)[1:, None]
    weights = np.maximum(0.0, np.minimum(lower, upper)) * (2.0 / (hz[2:] - hz[:-2]))[:, None]
    return weights.astype(np.float32)


class LogMel:
    """Whisper's input: the log10 mel power spectrogram of a Hann-windowed STFT (centred,
    reflect-padded; the last frame dropped), floored 8 decades under its peak and scaled
    to about -1..1. ``max_frames`` is Whisper's 30 s window in frames."""

    hop_length = HOP
    max_frames = WINDOW_S * SAMPLE_RATE // HOP

    def __init__(self, n_mels: int = N_MELS) -> None:
        self.filters = mel_filters(n_mels)
        self.window = np.hanning(N_FFT + 1)[:-1].astype(np.float32)

    def __call__(self, audio: NDArray[np.floating]) -> NDArray[np.float32]:
        """``audio``: 16 kHz samples in -1..1. Returns ``(n_mels, frames)``, one frame per 10 ms."""
        x = np.pad(np.asarray(audio, np.float32), (0, HOP))  # faster-whisper's trailing pad
        x = np.pad(x, N_FFT // 2, mode="reflect")
        frames = np.lib.stride_tricks.sliding_window_view(x, N_FFT)[::HOP]
        spectrum = np.fft.rfft(frames * self.window, n=N_FFT, axis=-1).T.astype(np.complex64)
        power = np.abs(spectrum[:, :-1]) ** 2
        log = np.log10(np.clip(self.filters @ power, 1e-10, None))
        log = np.maximum(log, log.max() - 8.0)
        out: NDArray[np.float32] = ((log + 4.0) / 4.0).astype(np.float32)
        return out


class WhisperTokens:
    """An English-only Whisper tokenizer (``tokenizer.json`` of the model's folder, read by
    Hugging Face ``tokenizers``): its special tokens, the text tokens that are not speech
    (speaker tags, music notes, brackets), encoding and decoding.

    Raises:
        OSError: the tokenizer file missing or unreadable.
    """

    def __init__(self, path: Path) -> None:
        import tokenizers

        try:
            self.tokenizer: Any = tokenizers.Tokenizer.from_file(str(path))
        except Exception as e:  # tokenizers raises its own Exception on a missing or broken file
            raise OSError(f"{path}: not a tokenizer file ({e})") from e
        self.sot, self.sot_prev, self.eot, self.no_timestamps = (
            self._id(t) for t in ("<|startoftranscript|>", "<|startofprev|>", "<|endoftext|>", "<|notimestamps|>")
        )

    def _id(self, token: str) -> int:
        found = self.tokenizer.token_to_id(token)
        if found is None:
            raise OSError(f"the tokenizer has no {token} token: not a Whisper tokenizer")
        return int(found)

    @property
    def sot_sequence(self) -> list[int]:
        """English-only models take no language or task token after the start."""
        return [self.sot]

    def encode(self, text: str) -> list[int]:
        return list(self.tokenizer.encode(text, add_special_tokens=False).ids)

    def decode(self, tokens: list[int]) -> str:
        return str(self.tokenizer.decode([t for t in tokens if t < self.eot]))

    @cached_property
    def suppressed(self) -> list[int]:
        """What the decoder may never write: the non-speech tokens and the special tokens
        of other tasks (faster-whisper's ``suppress_tokens=[-1]``)."""
        symbols = [*'"#()*+/:;<=>@[\\]^_`{|}~「」『』']
        symbols += ["<<", ">>", "<<<", ">>>", "--", "---", "-(", "-[", "('", '("', "((", "))", "(((", ")))",
                    "[[", "]]", "{{", "}}", "♪♪", "♪♪♪"]  # fmt: skip
        notes = set("♩♪♫♬♭♮♯")  # one first token whatever follows (U+2640..U+267F share two bytes)
        ids = {self.encode(" -")[0], self.encode(" '")[0]}  # hyphens and quotes only between words
        for symbol in symbols + sorted(notes):
            for tokens in (self.encode(symbol), self.encode(" " + symbol)):
                if len(tokens) == 1 or symbol in notes:
                    ids.add(tokens[0])
        nospeech = self.tokenizer.token_to_id("<|nospeech|>") or self.tokenizer.token_to_id("<|nocaptions|>")
        for special in ("<|transcribe|>", "<|translate|>", "<|startoftranscript|>", "<|startofprev|>",
                        "<|startoflm|>"):  # fmt: skip
            ids.add(self._id(special))
        ids.add(int(nospeech))
        return sorted(ids)
