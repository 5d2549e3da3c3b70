"""BlazePose (Google, Apache-2.0) on the LiteRT interpreter: MediaPipe's two-stage pose
pipeline without the MediaPipe runtime.

1. The detector (224 x 224, letterboxed, RGB in [-1, 1]) finds people: SSD anchors, box and
   keypoint decoding, weighted NMS; its first two keypoints (hips centre, a point fixing the
   body's size and rotation) give a rotated square region of interest.
2. The landmark model (256 x 256 crop of that region, RGB in [0, 1]) gives 33 body landmarks
   with visibility, a presence score, and two auxiliary landmarks from which the next frame's
   region is taken (tracking), so the detector runs again only when the person is lost.

Landmarks come back in image pixels in the ``blazepose33`` layout, confidence = visibility.

Several people: the detector's boxes after NMS, most confident first, up to ``max_people``;
the landmark model runs once per person on that person's own tracked region, and each person
keeps a track id (``Pose2D.person_id``) from frame to frame. While fewer than ``max_people``
are tracked, the detector looks for newcomers every ``redetect_every`` frames (and at once
when someone is lost); a region that drifts onto a person already tracked is dropped. The
operator's landmarks run on every frame, a bystander's on every ``bystander_every``-th
(:mod:`modalities.pose.schedule`; :meth:`BlazePose.focus` names the operator): a frame
returns the people whose landmarks ran on it.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from modalities.keypoints import Pose2D, layout
from modalities.models import ModelError, locate
from modalities.pose.models import BLAZEPOSE_DETECTOR, BLAZEPOSE_LANDMARKS
from modalities.pose.roi import Roi
from modalities.pose.schedule import RoleSchedule
from modalities.pose.ssd import AnchorSpec, Detections, decode, weighted_nms

FloatArray = NDArray[np.float64]
DETECTOR_INPUT = 224
LANDMARK_INPUT = 256
NUM_LANDMARKS = 39  # 33 body landmarks, then 6 auxiliary ones (33, 34: the tracking ROI)
BODY = 33


def _sigmoid(x: FloatArray) -> FloatArray:
    out: FloatArray = 1.0 / (1.0 + np.exp(-np.clip(x, -80, 80)))
    return out


BANNER = b"INFO: Created TensorFlow Lite XNNPACK delegate for CPU."


@contextlib.contextmanager
def _without_banner() -> Iterator[None]:
    """LiteRT's native code prints BANNER on stderr for every interpreter it builds: the
    process's stderr is caught while one is built and given back without that line (anything
    else written meanwhile still reaches stderr)."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as caught:
        os.dup2(caught.fileno(), 2)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            caught.seek(0)
            rest = b"".join(line for line in caught.read().splitlines(keepends=True) if line.rstrip() != BANNER)
            if rest:
                os.write(2, rest)


class _Model:
    """One LiteRT model, its input and outputs by shape."""

    def __init__(self, path: Path, threads: int) -> None:
        try:
            from ai_edge_litert.interpreter import Interpreter
        except ImportError as e:  # pragma: no cover - a dependency of the project
            raise ModelError("the LiteRT interpreter is missing: pip install ai-edge-litert") from e
        with _without_banner():
            self.interpreter: Any = Interpreter(model_path=str(path), num_threads=threads)
            self.interpreter.allocate_tensors()
        self.input = self.interpreter.get_input_details()[0]["index"]
        self.outputs = [d["index"] for d in self.interpreter.get_output_details()]

    def __call__(self, tensor: NDArray[np.float32]) -> list[NDArray[np.float32]]:
        self.interpreter.set_tensor(self.input, tensor)
        self.interpreter.invoke()
        return [self.interpreter.get_tensor(i) for i in self.outputs]


class BlazePose:
    """The :class:`~modalities.pose.PoseEstimator` on BlazePose (full landmark model).

    Args:
        models: the folder of the model files (default: :func:`models_dir`).
        threads: LiteRT threads per model.
        min_detection: the detector's score threshold.
        min_presence: below this presence score the landmarks are dropped and the person is
            searched for again.
        bystander_every: frames between two landmark passes of a person who is not the
            operator (:meth:`focus`); 1: everyone on every frame.

    Raises:
        ModelError: a model file is missing or not the expected one.
    """

    def __init__(self, models: Path | None = None, threads: int = 2, min_detection: float = 0.5,
                 min_presence: float = 0.5, max_people: int = 1, redetect_every: int = 10,
                 bystander_every: int = 1) -> None:  # fmt: skip
        if max_people < 1 or redetect_every < 1:
            raise ValueError(f"max_people and redetect_every must be at least 1, got {max_people}, {redetect_every}")
        self.schedule = RoleSchedule(bystander_every)
        self.detector = _Model(locate(BLAZEPOSE_DETECTOR, models), threads)
        self.landmarks = _Model(locate(BLAZEPOSE_LANDMARKS, models), threads)
        self.anchors = AnchorSpec().anchors()
        self.min_detection, self.min_presence = min_detection, min_presence
        self.max_people, self.redetect_every = max_people, redetect_every
        self.layout = layout("blazepose33")
        self._tracks: list[tuple[int, Roi]] = []  # (person id, next frame's region)
        self._next_id = 0
        self._since_detect = 0
        self.detector_runs = 0

    def reset(self) -> None:
        self._tracks = []
        self._since_detect = 0

    @property
    def tracked(self) -> int:
        """How many people are tracked now (a bystander whose landmarks did not run this frame included)."""
        return len(self._tracks)

    def focus(self, operator: int | None) -> None:
        """The operator's track id (None: nobody): their landmarks run on every frame."""
        self.schedule.focus(operator)

    def estimate(self, image_rgb: NDArray[np.uint8]) -> list[Pose2D]:
        if image_rgb.ndim != 3 or image_rgb.shape[2] != 3 or image_rgb.dtype != np.uint8:
            raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {image_rgb.shape} {image_rgb.dtype}")
        poses: list[Pose2D] = []
        kept: list[tuple[int, Roi]] = []
        lost = False
        for person_id, roi in self._tracks:
            if not self.schedule.due(person_id):
                kept.append((person_id, roi))  # still tracked, their region kept for the frame they run on
                continue
            found = self._landmarks(image_rgb, roi, person_id)
            if found is None:
                lost = True
            elif not any(_same_person(found[1], r) for _, r in kept):  # two regions on one person: keep the first
                poses.append(found[0])
                kept.append((person_id, found[1]))
        self._since_detect += 1
        if len(kept) < self.max_people and (lost or not kept or self._since_detect >= self.redetect_every):
            self._since_detect = 0
            for roi in self.detect_all(image_rgb):
                if len(kept) >= self.max_people:
                    break
                if any(_same_person(roi, r) for _, r in kept):
                    continue
                found = self._landmarks(image_rgb, roi, self._next_id)
                if found is not None and not any(_same_person(found[1], r) for _, r in kept):
                    poses.append(found[0])
                    kept.append((self._next_id, found[1]))
                    self._next_id += 1
        self._tracks = kept
        self.schedule.next_frame()
        return poses

    def detect(self, image_rgb: NDArray[np.uint8]) -> Roi | None:
        """The detector's region of interest for the most confident person, or None."""
        found = self.detect_all(image_rgb)
        return found[0] if found else None

    def detect_all(self, image_rgb: NDArray[np.uint8]) -> list[Roi]:
        """The detector's regions of interest, most confident person first."""
        self.detector_runs += 1
        h, w = image_rgb.shape[:2]
        scale = DETECTOR_INPUT / max(h, w)
        nw, nh = round(w * scale), round(h * scale)
        pad_x, pad_y = (DETECTOR_INPUT - nw) // 2, (DETECTOR_INPUT - nh) // 2
        canvas = np.zeros((DETECTOR_INPUT, DETECTOR_INPUT, 3), np.float32)
        resized = cv2.resize(image_rgb, (nw, nh), interpolation=cv2.INTER_AREA)
        canvas[pad_y : pad_y + nh, pad_x : pad_x + nw] = resized.astype(np.float32) / 127.5 - 1.0
        raw_boxes, raw_scores = self.detector(canvas[None])
        found: Detections = decode(raw_boxes[0], raw_scores[0], self.anchors, DETECTOR_INPUT, num_keypoints=4,
                                   min_score=self.min_detection)  # fmt: skip
        if not len(found):
            return []
        found = weighted_nms(found, 0.3)
        rois = []
        for i in np.argsort(-found.scores):
            kps = (found.keypoints[i] * DETECTOR_INPUT - [pad_x, pad_y]) / scale  # image pixels
            rois.append(Roi.from_alignment(kps[0], kps[1]))
        return rois

    def landmark_pass(self, image_rgb: NDArray[np.uint8], roi: Roi) -> tuple[FloatArray, float]:
        """The landmark model on ``roi``: (39, 5) raw landmarks (x, y, z in crop pixels,
        visibility and presence logits) and the presence score."""
        crop = roi.crop(image_rgb, LANDMARK_INPUT).astype(np.float32) / 255.0
        outputs = self.landmarks(crop[None])
        raw = next(o for o in outputs if o.size == NUM_LANDMARKS * 5).reshape(NUM_LANDMARKS, 5).astype(np.float64)
        return raw, float(next(o for o in outputs if o.size == 1).reshape(()))

    def _landmarks(self, image_rgb: NDArray[np.uint8], roi: Roi, person_id: int) -> tuple[Pose2D, Roi] | None:
        """The person's pose in ``roi`` and the region to track next frame; None when the
        landmark model sees nobody there."""
        raw, presence = self.landmark_pass(image_rgb, roi)
        if presence < self.min_presence:
            return None
        points = roi.to_image(raw[:, :2], LANDMARK_INPUT)
        h, w = image_rgb.shape[:2]
        visibility = _sigmoid(raw[:BODY, 3])
        inside = (points[:BODY, 0] >= 0) & (points[:BODY, 0] < w) & (points[:BODY, 1] >= 0) & (points[:BODY, 1] < h)
        keypoints = np.column_stack([points[:BODY], np.where(inside, visibility, 0.0)])
        return Pose2D(self.layout, keypoints, person_id), Roi.from_alignment(points[BODY], points[BODY + 1])


SAME_PERSON = 0.25  # of a region's side: a half-body person's region reaches down to the hips
# out of view, so it is about twice as wide as their shoulders; people standing side by side
# have their regions' centres a shoulder width or more apart, one person's two regions (a
# track's and the detector's) a tenth of a side or less


def _same_person(a: Roi, b: Roi) -> bool:
    """Two regions centred within a quarter of a region of each other frame one person."""
    return math.dist(a.center, b.center) < SAME_PERSON * max(a.size, b.size)
