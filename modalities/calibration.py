"""Workplane calibration: four corners in the camera frame from clicked RGB-D pixels or from
ArUco markers (one centred on each corner), in the order lower-left, upper-left,
upper-right, lower-right.

With depth, a marker's corner is its centre pixel deprojected at the robust depth there
(millimetre-accurate); without depth it is the marker's monocular pose (``solvePnP``, a few
millimetres to centimetres off, growing with distance). Several images are averaged.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from modalities.cell import Board
from modalities.errors import CalibrationError as CalibrationError
from modalities.geometry.depth import DepthImage, robust_depth
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.workplane import CORNER_NAMES

FloatArray = NDArray[np.float64]
DEFAULT_IDS = (100, 101, 102, 103)


def corners_from_pixels(
    pixels: ArrayLike, depth: DepthImage, intrinsics: CameraIntrinsics, window: int = 9
) -> FloatArray:
    """(4, 3) camera-frame corners of four clicked pixels (4, 2), at the robust depth there.

    Raises:
        CalibrationError: not four pixels, a pixel outside the image, or no valid depth
            around a pixel.
    """
    uv = np.asarray(pixels, dtype=np.float64)
    if uv.shape != (4, 2):
        raise CalibrationError(f"need 4 corner pixels (u, v) in the order {', '.join(CORNER_NAMES)}, got {uv.tolist()}")
    _check_size(depth, intrinsics)
    for name, (u, v) in zip(CORNER_NAMES, uv, strict=True):
        if not (0 <= u < intrinsics.width and 0 <= v < intrinsics.height):
            raise CalibrationError(
                f"{name} corner pixel ({u:g}, {v:g}) is outside the {intrinsics.width}x{intrinsics.height} image"
            )
    z = robust_depth(depth, uv, window)
    for name, (u, v), d in zip(CORNER_NAMES, uv, z, strict=True):
        if not np.isfinite(d):
            raise CalibrationError(
                f"{name} corner pixel ({u:g}, {v:g}) has no valid depth in a {window}x{window} window"
            )
    return intrinsics.deproject(uv, z)


def detect_markers(image: NDArray[np.uint8], dictionary: str = "DICT_ARUCO_ORIGINAL") -> dict[int, FloatArray]:
    """ArUco markers in a BGR or grey image: id -> (4, 2) corner pixels (ArUco's order:
    top-left, top-right, bottom-right, bottom-left of the marker)."""
    if not hasattr(cv2.aruco, dictionary):
        raise CalibrationError(f"unknown ArUco dictionary {dictionary!r} (e.g. DICT_ARUCO_ORIGINAL, DICT_4X4_50)")
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)), params)
    grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
    corners, ids, _ = detector.detectMarkers(grey)
    if ids is None:
        return {}
    return {
        int(i): np.asarray(c, dtype=np.float64).reshape(4, 2) for i, c in zip(ids.reshape(-1), corners, strict=True)
    }


def marker_centre(corners_px: ArrayLike) -> FloatArray:
    """The image of a square marker's centre: where its diagonals cross (exact under
    perspective, unlike the mean of the corners)."""
    c = np.asarray(corners_px, dtype=np.float64).reshape(4, 2)
    d1, d2 = c[2] - c[0], c[3] - c[1]
    denom = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(denom) < 1e-9:
        return c.mean(axis=0)
    s = ((c[1, 0] - c[0, 0]) * d2[1] - (c[1, 1] - c[0, 1]) * d2[0]) / denom
    return c[0] + s * d1


def marker_pose_centre(corners_px: ArrayLike, intrinsics: CameraIntrinsics, marker_size_m: float) -> FloatArray:
    """(3,) camera-frame centre of a marker from its monocular pose (no depth)."""
    half = marker_size_m / 2
    obj = np.array([[-half, half, 0], [half, half, 0], [half, -half, 0], [-half, -half, 0]])
    x, y = intrinsics.normalised(np.asarray(corners_px, dtype=np.float64).reshape(4, 2))
    img = np.stack([x, y], axis=-1)
    ok, _, tvec = cv2.solvePnP(obj, img, np.eye(3), None, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if not ok:
        raise CalibrationError("marker pose could not be solved")
    return np.asarray(tvec, dtype=np.float64).reshape(3)


@dataclass(frozen=True)
class ArucoCorners:
    """Corners found from markers: (4, 3) camera-frame corners, detections per corner, the
    spread of the per-image estimates (metres) and the method (``depth`` or ``pose``)."""

    corners_camera: FloatArray
    detections: tuple[int, int, int, int]
    spread_m: tuple[float, float, float, float]
    method: str


def corners_from_aruco(
    images: Sequence[NDArray[np.uint8]],
    intrinsics: CameraIntrinsics,
    *,
    depths: Sequence[DepthImage] = (),
    dictionary: str = "DICT_ARUCO_ORIGINAL",
    ids: Sequence[int] = DEFAULT_IDS,
    marker_size_m: float = 0.08,
    depth_window: int = 5,
    image_names: Sequence[str] = (),
) -> ArucoCorners:
    """Average the corners over the images. ``depths`` is empty (monocular pose), one depth
    image for all images (a static camera), or one per image.

    Raises:
        CalibrationError: a marker found in no image, a marker centre without depth, or
            image/depth sizes that do not match the intrinsics.
    """
    if not images:
        raise CalibrationError("need at least one image")
    if len(ids) != 4 or len(set(ids)) != 4:
        raise CalibrationError(
            f"need 4 different marker ids (lower-left, upper-left, upper-right, lower-right), got {list(ids)}"
        )
    if len(depths) not in (0, 1, len(images)):
        raise CalibrationError(f"give no depth image, one, or one per image ({len(images)}), not {len(depths)}")
    names = list(image_names) or [f"image {i + 1}" for i in range(len(images))]
    estimates: list[list[FloatArray]] = [[] for _ in range(4)]
    for k, image in enumerate(images):
        if image.shape[:2] != (intrinsics.height, intrinsics.width):
            raise CalibrationError(
                f"{names[k]} is {image.shape[1]}x{image.shape[0]}, "
                f"the intrinsics are {intrinsics.width}x{intrinsics.height}"
            )
        found = detect_markers(image, dictionary)
        depth = depths[k if len(depths) > 1 else 0] if depths else None
        if depth is not None:
            _check_size(depth, intrinsics)
        for j, marker_id in enumerate(ids):
            if marker_id not in found:
                continue
            if depth is None:
                estimates[j].append(marker_pose_centre(found[marker_id], intrinsics, marker_size_m))
                continue
            centre = marker_centre(found[marker_id])
            z = robust_depth(depth, centre[None], depth_window)[0]
            if not np.isfinite(z):
                raise CalibrationError(
                    f"{names[k]}: marker {marker_id} ({CORNER_NAMES[j]}) at pixel "
                    f"({centre[0]:.0f}, {centre[1]:.0f}) has no valid depth"
                )
            estimates[j].append(intrinsics.deproject(centre, z))
    missing = [f"{marker_id} ({CORNER_NAMES[j]})" for j, marker_id in enumerate(ids) if not estimates[j]]
    if missing:
        raise CalibrationError(
            f"marker {', '.join(missing)} not found in any of {len(images)} image(s) (dictionary {dictionary})"
        )
    corners = np.array([np.mean(e, axis=0) for e in estimates])
    spread = tuple(
        float(np.linalg.norm(np.asarray(e) - c, axis=1).max()) for e, c in zip(estimates, corners, strict=True)
    )
    counts = tuple(len(e) for e in estimates)
    return ArucoCorners(
        corners,
        (counts[0], counts[1], counts[2], counts[3]),
        (spread[0], spread[1], spread[2], spread[3]),
        "pose" if not depths else "depth",
    )


def _check_size(depth: DepthImage, intrinsics: CameraIntrinsics) -> None:
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise CalibrationError(
            f"depth image is {depth.shape[1]}x{depth.shape[0]}, "
            f"the intrinsics are {intrinsics.width}x{intrinsics.height}"
        )


def corners_of_board(board: Board, images: Sequence[NDArray[np.uint8]], intrinsics: CameraIntrinsics, *,
                     depths: Sequence[DepthImage] = ()) -> ArucoCorners:  # fmt: skip
    """:func:`corners_from_aruco` with ``board``'s own markers (``board.markers`` in the cell
    file: their dictionary, ids and size), read in one place."""
    return corners_from_aruco(images, intrinsics, depths=depths, dictionary=board.marker_dictionary,
                              ids=board.marker_ids, marker_size_m=board.marker_size_m)  # fmt: skip
