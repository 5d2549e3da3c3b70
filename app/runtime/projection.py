"""The projection image (the reference's ``/gesture_projection``): the workplane border, each
arm's ray from its origin joint through the wrist to the board, and the averaged points."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import cv2
import numpy as np
from numpy.typing import NDArray

from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.refinery import GesturePoint, PersonFrame
from modalities.workplane import Workplane

ARM_COLOURS = {"right": (60, 60, 230), "left": (230, 120, 40)}  # BGR


def _px(intrinsics: CameraIntrinsics, p_camera: Iterable[float]) -> tuple[int, int] | None:
    uv = intrinsics.project(np.asarray(list(p_camera), dtype=np.float64))
    if not np.all(np.isfinite(uv)) or np.any(np.abs(uv) > 1e5):
        return None
    return round(float(uv[0])), round(float(uv[1]))


def draw_projection(
    image: NDArray[np.uint8],
    workplane: Workplane,
    intrinsics: CameraIntrinsics,
    frames: Sequence[PersonFrame] = (),
    points: Sequence[GesturePoint] = (),
    targets_camera: Iterable[Iterable[float]] = (),
) -> NDArray[np.uint8]:
    """A copy of ``image`` (BGR) with the projection drawn on it; ``targets_camera`` are
    intended targets (camera frame), drawn as crosses."""
    out = image.copy()
    for target in targets_camera:
        centre = _px(intrinsics, target)
        if centre:
            cv2.drawMarker(out, centre, (0, 0, 0), cv2.MARKER_CROSS, 14, 2, cv2.LINE_AA)
    corners = [_px(intrinsics, c) for c in workplane.corners_camera]
    if all(c is not None for c in corners):
        cv2.polylines(out, [np.array(corners, dtype=np.int32)], True, (40, 200, 40), 2, cv2.LINE_AA)
    for frame in frames:
        for arm, sample in frame.arms.items():
            colour = ARM_COLOURS.get(arm, (200, 200, 200))
            origin, through = (
                _px(intrinsics, sample.origin_camera),
                _px(intrinsics, sample.through_camera),
            )
            if origin and through:
                cv2.arrowedLine(out, origin, through, colour, 2, cv2.LINE_AA, tipLength=0.15)
                if sample.hit_camera is not None:
                    hit = _px(intrinsics, sample.hit_camera)
                    if hit:
                        cv2.line(out, through, hit, colour, 1, cv2.LINE_AA)
    for point in points:
        centre = _px(intrinsics, point.p_camera)
        if centre:
            colour = ARM_COLOURS.get(point.arm, (200, 200, 200))
            cv2.circle(out, centre, 7, colour, -1, cv2.LINE_AA)
            cv2.circle(out, centre, 7, (255, 255, 255), 1, cv2.LINE_AA)
    return out
