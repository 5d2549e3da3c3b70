"""Axis-aligned boxes in image pixels, ``x_min, y_min, x_max, y_max``: overlap and
non-maximum suppression."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


def iou(box: FloatArray, boxes: FloatArray) -> FloatArray:
    """Intersection over union of one box (4,) with each of ``boxes`` (M, 4)."""
    lo = np.maximum(box[:2], boxes[:, :2])
    hi = np.minimum(box[2:], boxes[:, 2:])
    inter = np.prod(np.clip(hi - lo, 0.0, None), axis=1)
    area = np.prod(np.clip(box[2:] - box[:2], 0.0, None))
    areas = np.prod(np.clip(boxes[:, 2:] - boxes[:, :2], 0.0, None), axis=1)
    union = area + areas - inter
    out: FloatArray = np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)
    return out


def nms(boxes: FloatArray, scores: FloatArray, iou_threshold: float, classes: IntArray | None = None) -> IntArray:
    """Greedy non-maximum suppression: the indices kept, best score first. With ``classes``,
    boxes of different classes never suppress each other (class-wise NMS)."""
    if not 0.0 <= iou_threshold <= 1.0:
        raise ValueError(f"iou_threshold must be in [0, 1], got {iou_threshold}")
    order = np.argsort(-np.asarray(scores), kind="stable")
    keep: list[int] = []
    suppressed = np.zeros(len(order), dtype=bool)
    for rank, i in enumerate(order):
        if suppressed[rank]:
            continue
        keep.append(int(i))
        rest = order[rank + 1 :]
        overlap = iou(boxes[i], boxes[rest]) > iou_threshold
        if classes is not None:
            overlap &= classes[rest] == classes[i]
        suppressed[rank + 1 :] |= overlap
    return np.array(keep, dtype=np.intp)
