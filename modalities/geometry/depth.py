"""Depth images and robust depth sampling around a pixel."""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class DepthImage:
    """A depth image aligned to the colour stream.

    Attributes:
        data: (H, W) array, uint16 (RealSense: units of ``scale_m``) or float (metres times
            ``scale_m``); 0 and NaN mean "no depth".
        scale_m: metres per unit of ``data`` (0.001 for millimetre PNGs).
    """

    data: NDArray[np.generic]
    scale_m: float = 0.001

    def __post_init__(self) -> None:
        if self.data.ndim != 2:
            raise ValueError(f"depth image must be 2-D (H, W), got shape {self.data.shape}")
        if not (np.isfinite(self.scale_m) and self.scale_m > 0):
            raise ValueError(f"depth scale must be a positive number of metres, got {self.scale_m}")

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.data.shape[0]), int(self.data.shape[1]))

    def metres(self) -> FloatArray:
        """The whole image in metres (NaN where there is no depth)."""
        m = self.data.astype(np.float64) * self.scale_m
        m[~(m > 0)] = np.nan
        return m


@lru_cache(maxsize=8)
def _window_offsets(window: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    r = window // 2
    dv, du = np.mgrid[-r : r + 1, -r : r + 1]
    return dv.reshape(1, -1), du.reshape(1, -1)


def robust_depth(
    depth: DepthImage,
    pixels: ArrayLike,
    window: int = 5,
    min_m: float = 0.1,
    max_m: float = 10.0,
) -> FloatArray:
    """Median of the valid depths in a ``window`` x ``window`` square around each pixel.

    Holes (0, NaN), values outside ``[min_m, max_m]`` and window cells outside the image are
    ignored. Pixels that are not finite, or whose window holds no valid depth, give NaN.

    Args:
        pixels: (N, 2) pixel coordinates (u, v).
    Returns:
        (N,) depths in metres.
    """
    if window < 1 or window % 2 == 0:
        raise ValueError(f"depth window must be a positive odd number of pixels, got {window}")
    uv = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    height, width = depth.shape
    finite = np.asarray(np.isfinite(uv).all(axis=1))
    centre = np.where(finite[:, None], np.rint(uv), -(10**6)).astype(np.intp)
    dv, du = _window_offsets(window)
    vv = centre[:, 1:2] + dv
    uu = centre[:, 0:1] + du
    inside = (vv >= 0) & (vv < height) & (uu >= 0) & (uu < width)
    values = depth.data[np.clip(vv, 0, height - 1), np.clip(uu, 0, width - 1)]
    values = values.astype(np.float64)
    valid = inside & (values >= min_m / depth.scale_m) & (values <= max_m / depth.scale_m)
    values[~valid] = np.inf
    values.sort(axis=1)
    count = valid.sum(axis=1)
    rows = np.arange(len(uv))
    lo = values[rows, np.maximum(count - 1, 0) // 2]
    hi = values[rows, np.maximum(count, 1) // 2 - (count == 0)]
    out: FloatArray = np.where(count > 0, 0.5 * (lo + hi) * depth.scale_m, np.nan)
    return out


def robust_depths_at(
    depth: DepthImage,
    pixels: list[tuple[float, float]],
    window: int = 5,
    min_m: float = 0.1,
    max_m: float = 10.0,
) -> list[float]:
    """:func:`robust_depth` for a handful of pixels, in plain Python with one NumPy gather:
    the refinery's per-frame path, where NumPy's per-call cost would dominate. Same results.
    """
    data = depth.data
    height, width = data.shape
    r = window // 2
    umax, vmax = width - r - 0.5, height - r - 0.5
    centres = []
    for u, v in pixels:  # windows inside the image (and no NaN): one gather, else one by one
        if not (r <= u < umax and r <= v < vmax):
            return [robust_depth_at(depth, u, v, window, min_m, max_m) for u, v in pixels]
        centres.append(round(v) * width + round(u))
    if not centres or not data.flags.c_contiguous:
        return [robust_depth_at(depth, u, v, window, min_m, max_m) for u, v in pixels]
    block = data.ravel().take(np.array(centres)[:, None] + _flat_offsets(window, width))
    lo, hi, scale = min_m / depth.scale_m, max_m / depth.scale_m, depth.scale_m
    if block.dtype.kind not in "ui":
        return [_median_in_range(c, lo, hi, scale) for c in block.tolist()]
    block.sort(axis=1)  # integers: no NaN, so sort then cut the valid range by bisection
    out = []
    for cells in block.tolist():
        start, stop = bisect_left(cells, lo), bisect_right(cells, hi)
        n = stop - start
        out.append(0.5 * (cells[start + (n - 1) // 2] + cells[start + n // 2]) * scale if n else math.nan)
    return out


@lru_cache(maxsize=8)
def _flat_offsets(window: int, width: int) -> NDArray[np.intp]:
    dv, du = _window_offsets(window)
    offsets: NDArray[np.intp] = (dv * width + du).reshape(-1)
    return offsets


def _median_in_range(cells: list[float], lo: float, hi: float, scale: float) -> float:
    """Median of the values of ``cells`` in [lo, hi] (NaN excluded), times ``scale``."""
    if cells and type(cells[0]) is int:  # integers: no NaN, so sort then cut the valid range
        cells.sort()
        start, stop = bisect_left(cells, lo), bisect_right(cells, hi)
        good = cells[start:stop]
    else:
        good = sorted(x for x in cells if lo <= x <= hi)  # NaN fails both comparisons
    n = len(good)
    if n == 0:
        return math.nan
    return 0.5 * (good[(n - 1) // 2] + good[n // 2]) * scale


def robust_depth_at(
    depth: DepthImage, u: float, v: float, window: int = 5, min_m: float = 0.1, max_m: float = 10.0
) -> float:
    """:func:`robust_depth` of one pixel in plain Python. Same result."""
    if not (-1e9 < u < 1e9 and -1e9 < v < 1e9):  # NaN or absurd
        return math.nan
    r = window // 2
    ui, vi = round(u), round(v)
    height, width = depth.data.shape
    v0, v1 = max(vi - r, 0), min(vi + r + 1, height)
    u0, u1 = max(ui - r, 0), min(ui + r + 1, width)
    if v0 >= v1 or u0 >= u1:
        return math.nan
    cells = depth.data[v0:v1, u0:u1].ravel().tolist()
    return _median_in_range(cells, min_m / depth.scale_m, max_m / depth.scale_m, depth.scale_m)
