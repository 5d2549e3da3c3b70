"""Audio helpers: WAV files in, 16 kHz mono int16 out, and the speech part of a recording
found by its energy."""

from __future__ import annotations

import wave
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from modalities.asr import SAMPLE_RATE, AudioError

FRAME = SAMPLE_RATE // 100  # 10 ms


def resample(audio: NDArray[np.floating], rate: int, target: int = SAMPLE_RATE) -> NDArray[np.float64]:
    """Polyphase resampling (scipy) from ``rate`` to ``target`` Hz."""
    if rate == target:
        return np.asarray(audio, dtype=np.float64)
    from math import gcd

    from scipy.signal import resample_poly

    g = gcd(rate, target)
    out: NDArray[np.float64] = resample_poly(np.asarray(audio, dtype=np.float64), target // g, rate // g)
    return out


def to_int16(audio: NDArray[np.floating]) -> NDArray[np.int16]:
    return np.clip(np.rint(audio), -32768, 32767).astype(np.int16)


def read_wav(path: str | Path) -> NDArray[np.int16]:
    """A PCM WAV file (8, 16 or 32 bit, any rate, mono or stereo) as 16 kHz mono int16.

    Raises:
        AudioError: missing, not a WAV file, or a sample format we do not read.
    """
    path = Path(path)
    if not path.is_file():
        raise AudioError(f"{path}: no such audio file")
    try:
        with wave.open(str(path)) as w:
            width, channels, rate = w.getsampwidth(), w.getnchannels(), w.getframerate()
            data = w.readframes(w.getnframes())
    except (wave.Error, EOFError) as e:
        raise AudioError(f"{path}: not a PCM WAV file ({e})") from e
    if channels < 1 or rate < 1:
        raise AudioError(f"{path}: {channels} channel(s) at {rate} Hz; expected a PCM WAV file with audio in it")
    if width in (1, 2, 4):
        whole = len(data) // (width * channels) * width * channels
        if whole == 0:
            raise AudioError(f"{path}: no samples in it (an empty or truncated WAV file)")
        data = data[:whole]  # a file cut short mid-sample: the whole samples before the cut
    if width == 1:
        samples = (np.frombuffer(data, np.uint8).astype(np.float64) - 128) * 256
    elif width == 2:
        samples = np.frombuffer(data, "<i2").astype(np.float64)
    elif width == 4:
        samples = np.frombuffer(data, "<i4").astype(np.float64) / 65536
    else:
        raise AudioError(f"{path}: {8 * width}-bit samples; expected 8, 16 or 32-bit PCM")
    if channels > 1:
        samples = samples.reshape(-1, channels).mean(axis=1)
    return to_int16(resample(samples, rate))


def write_wav(path: str | Path, audio: NDArray[np.int16], rate: int = SAMPLE_RATE) -> None:
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(np.asarray(audio, dtype="<i2").tobytes())


def frame_energy_db(audio: NDArray[np.int16]) -> NDArray[np.float64]:
    """Energy of each 10 ms frame, dB (of int16 units squared)."""
    n = len(audio) // FRAME
    frames = np.asarray(audio[: n * FRAME], dtype=np.float64).reshape(n, FRAME)
    out: NDArray[np.float64] = 10 * np.log10((frames**2).mean(axis=1) + 1.0)
    return out


def speech_segment(audio: NDArray[np.int16], floor_db: float = 40.0, range_db: float = 35.0,
                   margin_s: float = 0.05, min_speech_s: float = 0.12,
                   above_noise_db: float = 12.0) -> NDArray[np.int16] | None:  # fmt: skip
    """The part of ``audio`` from the first to the last frame that is within ``range_db`` of
    the loudest one, ``above_noise_db`` over the noise floor (the quietest tenth of the
    frames) and above ``floor_db``, widened by ``margin_s``; None when nothing is that loud
    for ``min_speech_s`` (silence, or steady noise)."""
    energy = frame_energy_db(audio)
    if not len(energy):
        return None
    noise = float(np.percentile(energy, 10))
    threshold = max(floor_db, float(energy.max()) - range_db, noise + above_noise_db)
    active = np.flatnonzero(energy > threshold)
    if len(active) * FRAME < min_speech_s * SAMPLE_RATE:
        return None
    margin = round(margin_s * 100)
    start, end = max(int(active[0]) - margin, 0), min(int(active[-1]) + 1 + margin, len(energy))
    return audio[start * FRAME : end * FRAME]
