"""Single-shot detector decoding as MediaPipe's BlazeFace/BlazePose detectors need it: anchor
generation (``SsdAnchorsCalculator``), box and keypoint decoding
(``TensorsToDetectionsCalculator``) and weighted non-maximum suppression.

Coordinates are normalised to the detector's input square (0..1, x right, y down).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from modalities.geometry.boxes import iou

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class AnchorSpec:
    """MediaPipe's ``SsdAnchorsCalculatorOptions`` for fixed-size anchors.

    Layers with the same stride share one feature map; each layer puts one anchor per aspect
    ratio plus one interpolated anchor on every cell of its map (all of size 1 x 1 when
    ``fixed_anchor_size``).
    """

    input_size: int = 224
    strides: tuple[int, ...] = (8, 16, 32, 32, 32)
    aspect_ratios: tuple[float, ...] = (1.0,)
    interpolated_scale_aspect_ratio: float = 1.0
    anchor_offset: float = 0.5

    def anchors(self) -> FloatArray:
        """(N, 2) anchor centres (x, y), normalised."""
        centres: list[FloatArray] = []
        i = 0
        while i < len(self.strides):
            stride = self.strides[i]
            per_cell = 0
            while i < len(self.strides) and self.strides[i] == stride:  # layers sharing this map
                per_cell += len(self.aspect_ratios) + (1 if self.interpolated_scale_aspect_ratio > 0 else 0)
                i += 1
            size = int(np.ceil(self.input_size / stride))
            ys, xs = np.mgrid[0:size, 0:size]
            grid = np.stack([(xs + self.anchor_offset) / size, (ys + self.anchor_offset) / size], axis=-1)
            centres.append(np.repeat(grid.reshape(-1, 2), per_cell, axis=0))
        return np.concatenate(centres).astype(np.float64)


@dataclass(frozen=True)
class Detections:
    """Decoded detections, normalised to the detector's input.

    Attributes:
        boxes: (M, 4) ``x_min, y_min, x_max, y_max``.
        keypoints: (M, K, 2) keypoints (x, y).
        scores: (M,) probabilities.
    """

    boxes: FloatArray
    keypoints: FloatArray
    scores: FloatArray

    def __len__(self) -> int:
        return len(self.scores)


def decode(
    raw_boxes: NDArray[np.floating],
    raw_scores: NDArray[np.floating],
    anchors: FloatArray,
    input_size: int,
    num_keypoints: int,
    min_score: float = 0.5,
    score_clip: float = 100.0,
) -> Detections:
    """Boxes and keypoints from the raw tensors, above ``min_score``.

    Args:
        raw_boxes: (N, 4 + 2 K) per anchor: centre offset x, y, width, height, then the
            keypoints' offsets, in input pixels (MediaPipe's ``reverse_output_order``: x first).
        raw_scores: (N,) or (N, 1) logits.
        anchors: (N, 2) anchor centres from :meth:`AnchorSpec.anchors`.
    """
    boxes = np.asarray(raw_boxes, dtype=np.float64).reshape(len(anchors), -1)
    if boxes.shape[1] < 4 + 2 * num_keypoints:
        raise ValueError(f"raw boxes have {boxes.shape[1]} values per anchor, need {4 + 2 * num_keypoints}")
    logits = np.clip(np.asarray(raw_scores, dtype=np.float64).reshape(-1), -score_clip, score_clip)
    scores = 1.0 / (1.0 + np.exp(-logits))
    keep = scores >= min_score
    boxes, scores, a = boxes[keep], scores[keep], anchors[keep]
    centre = boxes[:, 0:2] / input_size + a
    half = boxes[:, 2:4] / input_size / 2
    kps = boxes[:, 4 : 4 + 2 * num_keypoints].reshape(-1, num_keypoints, 2) / input_size + a[:, None, :]
    return Detections(np.concatenate([centre - half, centre + half], axis=1), kps, scores)


def weighted_nms(detections: Detections, iou_threshold: float = 0.3) -> Detections:
    """MediaPipe's weighted non-maximum suppression: the detections overlapping the best one
    by more than ``iou_threshold`` are merged into it, boxes and keypoints averaged by score."""
    order = np.argsort(-detections.scores)
    remaining = list(order)
    boxes, kps, scores = [], [], []
    while remaining:
        best = remaining[0]
        overlap = iou(detections.boxes[best], detections.boxes[remaining])
        group = [remaining[k] for k in np.flatnonzero(overlap > iou_threshold)]
        group = group or [best]
        w = detections.scores[group][:, None]
        boxes.append((detections.boxes[group] * w).sum(0) / w.sum())
        kps.append((detections.keypoints[group] * w[:, :, None]).sum(0) / w.sum())
        scores.append(detections.scores[best])
        remaining = [r for r in remaining if r not in group]
    if not scores:
        return detections
    return Detections(np.array(boxes), np.array(kps), np.array(scores))
