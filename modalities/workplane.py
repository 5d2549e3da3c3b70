"""The calibrated workplane: four corners in the camera frame, its plane, frame and outline.

Corners come in the reference's order: lower-left, upper-left, upper-right, lower-right (as
seen in the camera image). The workplane frame has its origin at the lower-left corner, x
towards the lower-right corner, y towards the upper-left one, and z the plane normal on the
camera's side (right-handed). Points on the board have z = 0 in it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from modalities.errors import WorkplaneError as WorkplaneError
from modalities.geometry.intrinsics import CAMERA_FRAME
from modalities.geometry.plane import Plane
from modalities.geometry.polygon import points_in_polygon
from modalities.geometry.transform import RigidTransform
from modalities.schema import load_yaml

FloatArray = NDArray[np.float64]
CORNER_NAMES = ("lower_left", "upper_left", "upper_right", "lower_right")


CORNER_RANGE_M = 20.0  # a board's corners as a depth camera sees them: metres away, not kilometres


@dataclass(frozen=True)
class ShapeTolerance:
    """How far four corners may be from a flat rectangle before they are refused."""

    max_planarity_m: float = 0.02  # largest corner distance from the least-squares plane
    max_edge_mismatch: float = 0.15  # relative length difference of opposite edges
    max_angle_error_deg: float = 15.0  # corner angles off 90 degrees


@dataclass(frozen=True)
class Workplane:
    """A calibrated workplane.

    Attributes:
        corners_camera: (4, 3) corners in the camera frame, metres, in ``CORNER_NAMES`` order.
        camera_from_workplane: the workplane frame in the camera frame.
        plane_camera: the plane in the camera frame, normal towards the camera.
        outline_workplane: (4, 2) corners in the workplane frame (x, y), metres.
        rms_residual_m, max_residual_m: corner distances from the fitted plane.
        source: how it was calibrated (``aruco``, ``corners``, ``config``...).
        camera_frame: the camera frame's name (``st_cam_color_optical_frame``).
    """

    corners_camera: FloatArray
    camera_from_workplane: RigidTransform
    plane_camera: Plane
    outline_workplane: FloatArray
    rms_residual_m: float
    max_residual_m: float
    source: str = "unknown"
    camera_frame: str = CAMERA_FRAME

    @staticmethod
    def from_corners(
        corners_camera: ArrayLike,
        *,
        source: str = "unknown",
        camera_frame: str = CAMERA_FRAME,
        tolerance: ShapeTolerance | None = None,
    ) -> Workplane:
        """Build the workplane from four camera-frame corners (lower-left, upper-left,
        upper-right, lower-right). The camera is at the origin of ``corners_camera``'s frame.

        Raises:
            WorkplaneError: the corners are not finite, not in front of the camera, not roughly
                planar or rectangular, or in mirrored order (the board seen from below).
        """
        tol = tolerance or ShapeTolerance()
        c = np.asarray(corners_camera, dtype=np.float64)
        if c.shape != (4, 3) or not np.all(np.isfinite(c)):
            raise WorkplaneError(f"need 4 finite corners [x, y, z] in metres, got {c.tolist()}")
        if np.abs(c).max() > CORNER_RANGE_M:
            raise WorkplaneError(f"the corners must lie within {CORNER_RANGE_M:g} m of the camera, got {c.tolist()}")
        if np.any(c[:, 2] <= 0.0):
            behind = CORNER_NAMES[int(np.argmin(c[:, 2]))]
            raise WorkplaneError(
                f"the {behind} corner is not in front of the camera: z = {c[:, 2].min():.3f} m "
                "(an optical frame looks along +z, so every corner needs z > 0)"
            )
        try:
            fit = Plane.from_points(c)
        except ValueError as exc:
            raise WorkplaneError(f"corners do not span a plane: {exc}") from exc
        if fit.max_residual_m > tol.max_planarity_m:
            raise WorkplaneError(
                f"corners are not planar: a corner is {fit.max_residual_m * 100:.1f} cm off their "
                f"plane (at most {tol.max_planarity_m * 100:.1f} cm expected)"
            )
        _check_rectangular(c, tol)
        plane = fit.plane.facing(np.zeros(3))
        on_plane = c - plane.signed_distance(c)[:, None] * plane.normal
        origin = on_plane[0]
        x = on_plane[3] - origin
        x -= (x @ plane.normal) * plane.normal
        x /= np.linalg.norm(x)
        y = np.cross(plane.normal, x)
        if (on_plane[1] - origin) @ y <= 0:
            raise WorkplaneError(
                "corners are mirrored: expected the order lower-left, upper-left, upper-right, "
                "lower-right as seen in the image, with the camera above the board"
            )
        camera_from_workplane = RigidTransform(np.column_stack([x, y, plane.normal]), origin)
        outline = camera_from_workplane.inverse().apply(on_plane)[:, :2]
        return Workplane(
            c,
            camera_from_workplane,
            plane,
            outline,
            fit.rms_residual_m,
            fit.max_residual_m,
            source,
            camera_frame,
        )

    @property
    def normal_camera(self) -> FloatArray:
        return self.plane_camera.normal

    @property
    def size_m(self) -> tuple[float, float]:
        """Mean lengths of the lower/upper edges (x) and the left/right edges (y)."""
        c = self.outline_workplane
        width = 0.5 * (np.linalg.norm(c[3] - c[0]) + np.linalg.norm(c[2] - c[1]))
        height = 0.5 * (np.linalg.norm(c[1] - c[0]) + np.linalg.norm(c[2] - c[3]))
        return float(width), float(height)

    def base_from_camera(self, base_from_workplane: RigidTransform) -> RigidTransform:
        """The camera in the robot base frame, through this workplane (``base_from_workplane``
        from the cell: where the board lies for the robot)."""
        return base_from_workplane @ self.camera_from_workplane.inverse()

    def workplane_from_camera(self, p_camera: ArrayLike) -> FloatArray:
        """Camera-frame points (..., 3) in the workplane frame."""
        return self.camera_from_workplane.inverse().apply(p_camera)

    def contains(self, p_workplane_xy: ArrayLike) -> NDArray[np.bool_]:
        """Which workplane-frame points (N, 2) lie inside the board's outline."""
        return points_in_polygon(p_workplane_xy, self.outline_workplane)

    # -- files ------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        t = self.camera_from_workplane
        return {
            "source": self.source,
            "camera_frame": self.camera_frame,
            "corner_order": list(CORNER_NAMES),
            "corners_camera": _rounded(self.corners_camera),
            "normal_camera": _rounded(self.normal_camera),
            "camera_from_workplane": {
                "translation": _rounded(t.translation),
                "quaternion_xyzw": _rounded(t.quaternion_xyzw, 9),
            },
            "size_m": _rounded(np.array(self.size_m)),
            "planarity_rms_m": round(self.rms_residual_m, 6),
            "planarity_max_m": round(self.max_residual_m, 6),
        }

    def save(self, path: str | Path) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(
            "# Workplane calibration; corners_camera is the source of truth, the rest derives.\n"
            + yaml.safe_dump({"workplane": self.to_dict()}, sort_keys=False)
        )

    @staticmethod
    def load(path: str | Path, tolerance: ShapeTolerance | None = None) -> Workplane:
        """Read a workplane file written by :meth:`save` (or by hand: ``corners_camera`` is
        enough). Derived fields, when present, must agree with the corners.

        Raises:
            ConfigError: naming the file and the key that is wrong.
        """
        top = load_yaml(path)
        s = top.section("workplane")
        top.done()
        corners = s.raw("corners_camera")
        if not (isinstance(corners, list) and len(corners) == 4):
            raise s.error("corners_camera", "4 corners [x, y, z] in metres", corners)
        order = s.texts("corner_order", list(CORNER_NAMES))
        if tuple(order) != CORNER_NAMES:
            raise s.error("corner_order", f"{list(CORNER_NAMES)}", order)
        try:
            wp = Workplane.from_corners(
                np.array(corners, dtype=np.float64),
                source=s.text("source", "file"),
                camera_frame=s.text("camera_frame", CAMERA_FRAME),
                tolerance=tolerance,
            )
        except (ValueError, TypeError) as exc:
            raise s.error("corners_camera", f"a valid workplane ({exc})") from exc
        if "normal_camera" in s and not np.allclose(s.numbers("normal_camera", 3), wp.normal_camera, atol=1e-4):
            raise s.error(
                "normal_camera",
                f"the normal of the corners {_rounded(wp.normal_camera)}",
                s.raw("normal_camera"),
            )
        if "camera_from_workplane" in s:
            f = s.section("camera_from_workplane")
            translation, quaternion = f.numbers("translation", 3), f.numbers("quaternion_xyzw", 4)
            if not all(abs(v) <= 1.0 + 1e-6 for v in quaternion) or not 0.99 <= math.hypot(*quaternion) <= 1.01:
                raise f.error("quaternion_xyzw", "a unit quaternion x, y, z, w (as calibrate writes it)",
                              list(quaternion))  # fmt: skip
            saved = RigidTransform.from_quaternion(translation, quaternion)
            f.done()
            if not np.allclose(saved.as_matrix(), wp.camera_from_workplane.as_matrix(), atol=1e-4):
                raise s.error(
                    "camera_from_workplane",
                    "the frame the corners define",
                    s.raw("camera_from_workplane"),
                )
        if "size_m" in s and not np.allclose(s.numbers("size_m", 2, min=0.0), wp.size_m, atol=1e-3):
            raise s.error("size_m", f"the size of the corners {_rounded(np.array(wp.size_m))}", s.raw("size_m"))
        derived = {"planarity_rms_m": wp.rms_residual_m, "planarity_max_m": wp.max_residual_m}
        for key, value in derived.items():  # derived from the corners: a file saying otherwise was edited
            if key in s and not math.isclose(s.number(key, min=0.0), value, abs_tol=1e-4):
                raise s.error(key, f"the corners' {value:.6f} m", s.raw(key))
        s.done()
        return wp


def _check_rectangular(c: FloatArray, tol: ShapeTolerance) -> None:
    edges = {
        "lower": c[3] - c[0],
        "upper": c[2] - c[1],
        "left": c[1] - c[0],
        "right": c[2] - c[3],
    }
    lengths = {k: float(np.linalg.norm(v)) for k, v in edges.items()}
    if min(lengths.values()) < 1e-3:
        raise WorkplaneError(f"two corners coincide (edge lengths {lengths})")
    for a, b in (("lower", "upper"), ("left", "right")):
        mismatch = abs(lengths[a] - lengths[b]) / max(lengths[a], lengths[b])
        if mismatch > tol.max_edge_mismatch:
            raise WorkplaneError(
                f"corners are not rectangular: {a} edge {lengths[a] * 100:.1f} cm vs {b} edge "
                f"{lengths[b] * 100:.1f} cm (at most {tol.max_edge_mismatch:.0%} apart expected)"
            )
    for i, name in enumerate(CORNER_NAMES):
        a = c[(i + 1) % 4] - c[i]
        b = c[(i - 1) % 4] - c[i]
        angle = np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))
        if abs(angle - 90.0) > tol.max_angle_error_deg:
            raise WorkplaneError(
                f"corners are not rectangular: the {name} corner's angle is {angle:.0f} degrees "
                f"(90 +- {tol.max_angle_error_deg:.0f} expected); are they in the order "
                f"{', '.join(CORNER_NAMES)}?"
            )


def _rounded(a: ArrayLike, digits: int = 6) -> Any:
    return np.round(np.asarray(a, dtype=np.float64), digits).tolist()
