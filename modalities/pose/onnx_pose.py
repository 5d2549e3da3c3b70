"""Pose models the user brings, as ONNX files, through onnxruntime. Four output heads:

- ``heatmap``: top-down, COCO-17 heatmaps (1, 17, h, w) (SimpleBaseline, HRNet, ViTPose);
- ``simcc``: top-down, COCO-17 SimCC vectors (1, 17, W k) and (1, 17, H k) (RTMPose
  exports; ``k`` = ``simcc_split``);
- ``yolo_pose``: bottom-up, Ultralytics YOLO-pose (1, 4 + 1 + 17 x 3, N) on the letterboxed
  image: box, person score, keypoints (x, y, confidence); several people;
- ``openpose``: bottom-up OpenPose-18 heatmaps (the first 18 channels of the output, at the
  model's stride); one person (the strongest peak per joint; no part-affinity grouping).

Top-down heads run on each person's box (from ``person_boxes``, by default the BlazePose
detector's, else the whole image), widened to the model's aspect ratio and by 25 %.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from modalities.detectors.letterbox import letterbox
from modalities.detectors.onnx_session import open_session, static_input_size
from modalities.geometry.boxes import nms
from modalities.keypoints import Pose2D, layout
from modalities.models import ModelError

FloatArray = NDArray[np.float64]
HEADS = ("heatmap", "simcc", "yolo_pose", "openpose")
IMAGENET_MEAN = (123.675, 116.28, 103.53)
IMAGENET_STD = (58.395, 57.12, 57.375)
Box = tuple[float, float, float, float]


@dataclass(frozen=True)
class OnnxPoseConfig:
    """``perception: {pose: {estimator: onnx, ...}}`` in the cell configuration.

    Attributes:
        model: the ONNX file.
        head: one of :data:`HEADS`.
        input_size: (width, height); None: the model's own fixed size.
        mean, std: per RGB channel, on 0..255 values (``(x - mean) / std``); None: ImageNet's
            for the top-down heads, 0 and 255 for ``yolo_pose``, 128 and 256 for ``openpose``.
        simcc_split: SimCC bins per input pixel.
        score_threshold: ``yolo_pose``: person score; every head: below this joint confidence
            a keypoint is reported with its confidence but the refinery may drop it.
        iou_threshold: ``yolo_pose`` NMS.
    """

    model: Path
    head: str
    input_size: tuple[int, int] | None = None
    mean: tuple[float, float, float] | None = None
    std: tuple[float, float, float] | None = None
    simcc_split: float = 2.0
    score_threshold: float = 0.5
    iou_threshold: float = 0.45
    threads: int = 2

    def __post_init__(self) -> None:
        if self.head not in HEADS:
            raise ValueError(f"pose head must be one of {', '.join(HEADS)}, got {self.head!r}")
        if self.simcc_split <= 0:
            raise ValueError(f"simcc_split must be positive, got {self.simcc_split}")


def _normalisation(config: OnnxPoseConfig) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    default = {"yolo_pose": ((0.0,) * 3, (255.0,) * 3), "openpose": ((128.0,) * 3, (256.0,) * 3)}
    mean, std = default.get(config.head, (IMAGENET_MEAN, IMAGENET_STD))
    return np.array(config.mean or mean, np.float32), np.array(config.std or std, np.float32)


def peaks_2d(heatmaps: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(K, 2) peak positions (x, y) in heatmap cells, with the usual quarter-cell shift
    towards the higher neighbour, and (K,) peak values, of (K, h, w) heatmaps."""
    k, h, w = heatmaps.shape
    flat = heatmaps.reshape(k, -1)
    idx = np.argmax(flat, axis=1)
    values = flat[np.arange(k), idx]
    ys, xs = np.divmod(idx, w)
    points = np.stack([xs, ys], axis=1).astype(np.float64)
    for j in range(k):
        x, y = int(xs[j]), int(ys[j])
        if 0 < x < w - 1:
            points[j, 0] += 0.25 * np.sign(heatmaps[j, y, x + 1] - heatmaps[j, y, x - 1])
        if 0 < y < h - 1:
            points[j, 1] += 0.25 * np.sign(heatmaps[j, y + 1, x] - heatmaps[j, y - 1, x])
    return points, values


def simcc_peaks(simcc_x: FloatArray, simcc_y: FloatArray, split: float) -> tuple[FloatArray, FloatArray]:
    """(K, 2) positions in input pixels and (K,) confidences (the lower of the two maxima,
    as MMPose does) from SimCC vectors (K, W k) and (K, H k)."""
    x = np.argmax(simcc_x, axis=1) / split
    y = np.argmax(simcc_y, axis=1) / split
    values = np.minimum(simcc_x.max(axis=1), simcc_y.max(axis=1))
    return np.stack([x, y], axis=1), values


def _crop_transform(box: Box, size: tuple[int, int], padding: float = 1.25) -> FloatArray:
    """(2, 3) affine map from crop pixels to image pixels: the box widened to the crop's
    aspect ratio, then by ``padding``, centred."""
    x0, y0, x1, y1 = box
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    w, h = max(x1 - x0, 1.0), max(y1 - y0, 1.0)
    aspect = size[0] / size[1]
    w, h = (h * aspect, h) if w / h < aspect else (w, w / aspect)
    k = w * padding / size[0]
    return np.array([[k, 0.0, cx - k * size[0] / 2], [0.0, k, cy - k * size[1] / 2]])


class OnnxPose:
    """The :class:`~modalities.pose.PoseEstimator` on an ONNX pose model.

    Raises:
        ModelError: missing or unloadable model; no fixed input size and none configured;
            outputs that do not fit the head.
    """

    def __init__(self, config: OnnxPoseConfig, person_boxes: Callable[[NDArray[np.uint8]], list[Box]] | None = None):
        self.config = config
        self.session = open_session(config.model, config.threads)
        self.input_name = self.session.get_inputs()[0].name
        size = config.input_size or static_input_size(self.session)
        if size is None:
            raise ModelError(f"{config.model}: the input size is not fixed; give it as `input_size: [W, H]`")
        self.input_size = size
        self.mean, self.std = _normalisation(config)
        self.layout = layout("openpose18" if config.head == "openpose" else "coco17")
        self.person_boxes = person_boxes

    def reset(self) -> None:
        pass

    def _run(self, image: NDArray[np.uint8]) -> list[NDArray[np.float32]]:
        tensor = ((image.astype(np.float32) - self.mean) / self.std).transpose(2, 0, 1)[None]
        outputs: list[NDArray[np.float32]] = self.session.run(None, {self.input_name: np.ascontiguousarray(tensor)})
        return outputs

    def estimate(self, image_rgb: NDArray[np.uint8]) -> list[Pose2D]:
        if image_rgb.ndim != 3 or image_rgb.shape[2] != 3 or image_rgb.dtype != np.uint8:
            raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {image_rgb.shape} {image_rgb.dtype}")
        if self.config.head == "yolo_pose":
            return self._yolo_pose(image_rgb)
        if self.config.head == "openpose":
            return self._openpose(image_rgb)
        h, w = image_rgb.shape[:2]
        boxes = self.person_boxes(image_rgb) if self.person_boxes else []
        poses = []
        for box in boxes or [(0.0, 0.0, float(w), float(h))]:
            m = _crop_transform(box, self.input_size)
            crop = cv2.warpAffine(image_rgb, m, self.input_size, flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
            outputs = self._run(np.asarray(crop, np.uint8))
            points, conf = self._top_down(outputs)
            image_points = points @ m[:, :2].T + m[:, 2]
            poses.append(Pose2D(self.layout, np.column_stack([image_points, conf])))
        return poses

    def _top_down(self, outputs: Sequence[NDArray[np.float32]]) -> tuple[FloatArray, FloatArray]:
        """Keypoints (17, 2) in input pixels and confidences, from the head's outputs."""
        k = self.layout.size
        if self.config.head == "simcc":
            if len(outputs) < 2:
                raise ModelError(f"{self.config.model}: a SimCC model has two outputs (x, y), got {len(outputs)}")
            sx, sy = (np.asarray(o, np.float64).reshape(k, -1) for o in outputs[:2])
            return simcc_peaks(sx, sy, self.config.simcc_split)
        maps = np.asarray(outputs[0], np.float64)
        if maps.ndim != 4 or maps.shape[1] != k:
            raise ModelError(f"{self.config.model}: heatmaps must be (1, {k}, h, w), got {maps.shape}")
        cells, conf = peaks_2d(maps[0])
        stride = np.array([self.input_size[0] / maps.shape[3], self.input_size[1] / maps.shape[2]])
        return (cells + 0.5) * stride - 0.5, conf

    def _openpose(self, image_rgb: NDArray[np.uint8]) -> list[Pose2D]:
        canvas, box = letterbox(image_rgb, self.input_size, fill=0)
        maps = np.asarray(self._run(canvas)[0], np.float64)
        if maps.ndim != 4 or maps.shape[1] < 18:
            raise ModelError(f"{self.config.model}: OpenPose output must be (1, >= 18, h, w), got {maps.shape}")
        cells, conf = peaks_2d(maps[0, :18])
        stride = np.array([self.input_size[0] / maps.shape[3], self.input_size[1] / maps.shape[2]])
        points = box.to_image((cells + 0.5) * stride - 0.5)
        if float(conf.max()) < self.config.score_threshold:
            return []
        return [Pose2D(self.layout, np.column_stack([points, conf]))]

    def _yolo_pose(self, image_rgb: NDArray[np.uint8]) -> list[Pose2D]:
        canvas, box = letterbox(image_rgb, self.input_size)
        out = np.asarray(self._run(canvas)[0], np.float64)
        out = out[0] if out.ndim == 3 else out
        k = self.layout.size
        if out.shape[0] != 5 + 3 * k:
            raise ModelError(f"{self.config.model}: YOLO-pose output must be (1, {5 + 3 * k}, N), got {out.shape}")
        rows = out.T
        rows = rows[rows[:, 4] >= self.config.score_threshold]
        cx, cy, bw, bh = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
        boxes = np.stack([cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2], axis=1)
        poses = []
        for i in nms(boxes, rows[:, 4], self.config.iou_threshold):
            kps = rows[i, 5:].reshape(k, 3)
            poses.append(Pose2D(self.layout, np.column_stack([box.to_image(kps[:, :2]), kps[:, 2]])))
        return poses


def blazepose_person_boxes(models: Path | None = None) -> Callable[[NDArray[np.uint8]], list[Box]]:
    """Person boxes from the BlazePose detector (an upright box around each region of
    interest, most confident first)."""
    from modalities.pose.blazepose import BlazePose

    detector = BlazePose(models)

    def boxes(image: NDArray[np.uint8]) -> list[Box]:
        out = []
        for roi in detector.detect_all(image):
            half = roi.size / 2 / 1.25  # the person, without MediaPipe's margin
            x, y = roi.center
            out.append((x - half, y - half, x + half, y + half))
        return out

    return boxes
