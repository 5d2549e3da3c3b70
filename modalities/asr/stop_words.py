"""The stop-word network: which stop word, if any, ends a second of audio.

A small network judges the last second of an utterance, up to the quiet after it: log-mel
features (40 bands, 20 ms frames), normalised per band over the window (the channel) and to
its loudest frame (the gain), one hidden layer of ReLUs, one output per class of
:data:`CLASSES`. It is trained by ``python -m app train-stop``
(:mod:`app.training.stop_words`: the voices, sentences, conditions and windows are in that
module) on synthetic voices only; the bench's held-out voices are never among them.

The weights ship with the code (``stop_words.npz`` beside this module), pinned by
:data:`WEIGHTS_SHA256`: a file that is not the one trained is refused, never half-used.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from modalities.asr import SAMPLE_RATE, RecogniserError
from modalities.models import sha256

CLASSES = ("other", "stop", "cancel", "abort")  # what the network tells apart; "other": no stop word ends it
WINDOW = SAMPLE_RATE  # samples judged: the last second, the quiet after the word included
WEIGHTS = Path(__file__).with_name("stop_words.npz")
WEIGHTS_SHA256 = "454f9553c5a2d555616fdaabf5d29149d891194f040dc79cf70578c35702895e"

_MELS, _FFT, _FRAME, _HOP = 40, 512, 400, 160  # bands; samples per FFT, per frame (25 ms), per hop (10 ms)
_HANN = np.hanning(_FRAME)
_FLOOR = -12.0  # log-energy floor below the window's loudest band value (natural log, ~52 dB)


@cache
def _mel_filters(warp: float = 1.0) -> NDArray[np.float64]:
    """(bands, FFT bins) triangular filters from 60 to 7600 Hz, on the mel scale; ``warp``
    scales the band edges (a vocal-tract-length change, used to augment the training)."""

    def hz(m: NDArray[np.float64]) -> NDArray[np.float64]:
        return 700.0 * (10.0 ** (m / 2595.0) - 1.0)

    def mel(f: float) -> float:
        return 2595.0 * float(np.log10(1.0 + f / 700.0))

    edges = hz(np.linspace(mel(60.0 * warp), mel(min(7600.0 * warp, 7990.0)), _MELS + 2))
    bins = np.fft.rfftfreq(_FFT, 1.0 / SAMPLE_RATE)
    filters = np.zeros((_MELS, len(bins)))
    for i in range(_MELS):
        low, centre, high = edges[i : i + 3]
        filters[i] = np.clip(np.minimum((bins - low) / (centre - low), (high - bins) / (high - centre)), 0.0, None)
    return filters


def features(window: NDArray[np.int16], warp: float = 1.0) -> NDArray[np.float32]:
    """The network's input for the last :data:`WINDOW` samples of ``window`` (zeros before a
    shorter one): 40 bands x 49 frames of 20 ms, flattened band by band."""
    x = np.asarray(window, np.float64).reshape(-1)[-WINDOW:] / 32768.0
    x = np.concatenate([np.zeros(WINDOW - len(x)), x])
    frames = np.lib.stride_tricks.sliding_window_view(x, _FRAME)[::_HOP] * _HANN
    power = np.abs(np.fft.rfft(frames, _FFT)) ** 2
    m = np.log(_mel_filters(warp) @ power.T + 1e-8)  # (bands, 10 ms frames)
    m = m[:, : m.shape[1] // 2 * 2].reshape(_MELS, -1, 2).mean(axis=2)  # 20 ms frames
    m = np.maximum(m - m.max(), _FLOOR)
    m -= m.mean(axis=1, keepdims=True)
    return m.astype(np.float32).ravel()


class StopWordNet:
    """The trained network: :meth:`probabilities` of each class of :data:`CLASSES`.

    Raises:
        RecogniserError: the weights file missing, or not the one pinned (naming it).
    """

    def __init__(self, path: Path = WEIGHTS, digest: str | None = WEIGHTS_SHA256) -> None:
        if not path.is_file():
            raise RecogniserError(f"{path}: the stop-word network's weights are missing (python -m app train-stop)")
        if digest is not None and (got := sha256(path)) != digest:
            raise RecogniserError(f"{path}: sha256 {got}, expected {digest} (the weights the code was measured with)")
        with np.load(path) as w:
            classes = tuple(str(c) for c in w["classes"])
            if classes != CLASSES:
                raise RecogniserError(f"{path}: classes {list(classes)}, expected {list(CLASSES)}")
            self.mean, self.scale = w["mean"], w["scale"]
            self.w1, self.b1, self.w2, self.b2 = w["w1"], w["b1"], w["w2"], w["b2"]

    def probabilities(self, x: NDArray[np.float32]) -> NDArray[np.float64]:
        """(N, classes) for (N, features) rows of :func:`features`."""
        h = np.maximum(((x - self.mean) / self.scale) @ self.w1 + self.b1, 0.0)
        z = h @ self.w2 + self.b2
        z = np.exp(z - z.max(axis=1, keepdims=True))
        return np.asarray(z / z.sum(axis=1, keepdims=True), np.float64)

    def judge(self, window: NDArray[np.int16]) -> dict[str, float]:
        """Each stop word's probability of ending ``window``."""
        p = self.probabilities(features(window)[None, :])[0]
        return {c: float(p[i]) for i, c in enumerate(CLASSES) if c != "other"}


def save(path: Path, mean: NDArray[np.floating], scale: NDArray[np.floating],
         weights: list[NDArray[np.floating]], biases: list[NDArray[np.floating]]) -> str:  # fmt: skip
    """Write a trained network (one hidden layer) as :class:`StopWordNet` reads it; its sha256."""
    w1, w2 = weights
    b1, b2 = biases
    np.savez_compressed(path, classes=np.array(CLASSES), mean=np.float32(mean), scale=np.float32(scale),
                        w1=np.float32(w1), b1=np.float32(b1), w2=np.float32(w2), b2=np.float32(b2))  # fmt: skip
    return sha256(path)
