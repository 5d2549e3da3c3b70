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
    """Polyphase resampling from ``rate`` to ``target`` Hz, as ``scipy.signal.resample_poly``
    does it by default (its filter, padding and alignment; the tests hold it to scipy's
    output): the rates' ratio up/down in lowest terms, a Kaiser-windowed (beta 5) sinc
    low-pass of 20 * max(up, down) + 1 taps at the lower Nyquist frequency, and the output
    centred on the input. Numpy only: a cell needs no scipy for a microphone at 44.1 kHz."""
    x = np.asarray(audio, dtype=np.float64)
    if rate == target:
        return x
    from math import gcd

    g = gcd(rate, target)
    up, down = target // g, rate // g
    n_out = -(-len(x) * up // down)
    half = 10 * max(up, down)
    taps = np.arange(2 * half + 1) - half
    h = np.sinc(taps / max(up, down)) * np.kaiser(2 * half + 1, 5.0)
    h *= up / h.sum()
    pre = down - half % down  # zeros before the filter: output sample 0 at the input's start
    skip = (half + pre) // down
    post = 0
    while ((len(x) - 1) * up + 2 * half + pre + post) // down + 1 < n_out + skip:
        post += 1
    h = np.concatenate((np.zeros(pre), h, np.zeros(post)))
    return _upfirdn(h, x, up, down, skip, n_out)


def _upfirdn(h: NDArray[np.float64], x: NDArray[np.float64], up: int, down: int, first: int,
             count: int) -> NDArray[np.float64]:  # fmt: skip
    """Samples ``first`` to ``first + count`` of ``x`` upsampled by ``up`` (zeros between),
    filtered by ``h`` and downsampled by ``down``, computed phase by phase: each output
    sample is one dot product of a phase of ``h`` with the input samples it reaches."""
    n = -(-len(h) // up)  # the taps of each phase
    flat = np.zeros(n * up)
    flat[: len(h)] = h
    phases = flat.reshape(n, up).T  # phases[p, i] = h[i * up + p]
    padded = np.concatenate((np.zeros(n - 1), x, np.zeros(n + 1)))
    out = np.empty(count)
    back = np.arange(n)
    for start in range(0, count, 16384):  # bounded memory for long recordings
        t = np.arange(start + first, min(count, start + 16384) + first) * down
        newest = t // up + n - 1  # the newest input sample each output reaches, in ``padded``
        out[start : start + len(t)] = np.einsum("ki,ki->k", phases[t % up], padded[newest[:, None] - back])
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
