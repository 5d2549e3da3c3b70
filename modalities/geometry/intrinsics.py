"""Pinhole camera intrinsics with RealSense's Brown-Conrady distortion models.

Pixels are ``(u, v)``: u to the right, v down, the centre of the top-left pixel at (0, 0).
Camera-frame points are optical: z forward (metres), x right, y down.

Distortion models (coefficients ``k1, k2, p1, p2, k3``):

- ``none``: pure pinhole.
- ``brown_conrady``: distortion applied when projecting, inverted iteratively when
  deprojecting (OpenCV's and ROS's ``plumb_bob``).
- ``inverse_brown_conrady``: RealSense colour streams; the coefficients map distorted to
  undistorted coordinates, so deprojection is direct and projection iterative in librealsense
  (we follow librealsense's formulas exactly).
- ``modified_brown_conrady``: librealsense's variant, projection like ``inverse_brown_conrady``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from modalities.schema import ConfigError, Section, load_yaml

CAMERA_FRAME = "st_cam_color_optical_frame"  # the colour optical frame when nothing names it (the reference's st_cam)

FloatArray = NDArray[np.float64]
_ITERATIONS = 10  # librealsense's empirically chosen count
# How far a pixel of the image may land from itself, undistorted and distorted again: a strong
# barrel lens (k1 -0.4, k2 0.2, k3 -0.05 at 1280x720) lands 1 px off at the corners after the
# inverse's iterations; coefficients no lens has land at NaN, infinity or 1e252 px.
ROUND_TRIP_PX = 5.0
IMAGE_SIDE_PX = (16, 16384)  # what a camera gives; 100000 x 100000 is a typo (and 74 GiB of depth)
FOCAL_PX = (1.0, 1e6)  # below 1 pixel the field of view is all but 180 degrees


class DistortionModel(Enum):
    NONE = "none"
    BROWN_CONRADY = "brown_conrady"
    INVERSE_BROWN_CONRADY = "inverse_brown_conrady"
    MODIFIED_BROWN_CONRADY = "modified_brown_conrady"


# Names other tools write for the same models.
_MODEL_ALIASES = {
    "none": DistortionModel.NONE,
    "brown_conrady": DistortionModel.BROWN_CONRADY,
    "plumb_bob": DistortionModel.BROWN_CONRADY,
    "rational_polynomial": None,  # recognised, refused with a clear message
    "inverse_brown_conrady": DistortionModel.INVERSE_BROWN_CONRADY,
    "modified_brown_conrady": DistortionModel.MODIFIED_BROWN_CONRADY,
}


@dataclass(frozen=True)
class CameraIntrinsics:
    """Intrinsics of one image stream.

    Attributes:
        width, height: image size in pixels.
        fx, fy: focal lengths in pixels; ppx, ppy: principal point in pixels.
        model: the distortion model; coeffs: (k1, k2, p1, p2, k3).
    """

    width: int
    height: int
    fx: float
    fy: float
    ppx: float
    ppy: float
    model: DistortionModel = DistortionModel.NONE
    coeffs: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    distorted: bool = field(init=False, repr=False, compare=False)
    reach: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        low, high = IMAGE_SIDE_PX
        if not (low <= self.width <= high and low <= self.height <= high):
            raise ValueError(f"image size must be {low} to {high} pixels a side, got {self.width}x{self.height}")
        for name in ("fx", "fy", "ppx", "ppy"):
            value = getattr(self, name)
            if not np.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value}")
        low_f, high_f = FOCAL_PX
        if not (low_f <= self.fx <= high_f and low_f <= self.fy <= high_f):
            raise ValueError(f"focal lengths must be {low_f:g} to {high_f:g} pixels, got fx={self.fx}, fy={self.fy}")
        if not (0 <= self.ppx <= self.width and 0 <= self.ppy <= self.height):
            raise ValueError(
                f"the principal point must lie in the {self.width}x{self.height} image, got ({self.ppx}, {self.ppy})"
            )
        coeffs = tuple(float(c) for c in self.coeffs)
        if len(coeffs) != 5 or not all(np.isfinite(coeffs)):
            raise ValueError(f"coeffs must be 5 finite numbers (k1 k2 p1 p2 k3), got {coeffs}")
        object.__setattr__(self, "coeffs", coeffs)
        distorted = self.model is not DistortionModel.NONE and any(c != 0.0 for c in coeffs)
        object.__setattr__(self, "distorted", distorted)
        object.__setattr__(self, "reach", math.inf)
        if distorted:
            self._check_radial_one_to_one()
            self._check_maps_the_image_back()

    def _check_radial_one_to_one(self) -> None:
        """The radial distortion must map the image one to one: the polynomial's radius
        ``r (1 + k1 r^2 + k2 r^4 + k3 r^6)`` has to grow until it covers the image's corners
        (normalised radius; for the inverse model over the image itself, whose pixels are the
        distorted ones). Beyond the image it may turn, as fitted lens models do.

        Sets ``reach``: the undistorted normalised radius up to which the model is one to one
        (where its radius first stops growing, or 4 times the corners' when it never does
        that far); :meth:`project` gives NaN beyond it, where the polynomial means nothing.

        Raises:
            ValueError: the coefficients fold the image (two radii give the same pixel).
        """
        k1, k2, _, _, k3 = self.coeffs
        corner = max(math.hypot((u - self.ppx) / self.fx, (v - self.ppy) / self.fy)
                     for u in (0, self.width) for v in (0, self.height))  # fmt: skip
        r = np.linspace(0.0, corner * 4.0, 4001)
        r2 = r * r
        with np.errstate(over="ignore", invalid="ignore"):  # huge coefficients: _check_maps_the_image_back names them
            mapped = r * (1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2)
            slope = 1 + 3 * k1 * r2 + 5 * k2 * r2 * r2 + 7 * k3 * r2 * r2 * r2
        if self.model is DistortionModel.INVERSE_BROWN_CONRADY:
            needed = r <= corner  # the image's own radii
        else:  # the undistorted radii up to the one that reaches the corners
            reached = np.flatnonzero(mapped >= corner)
            needed = r <= (r[reached[0]] if len(reached) else r[-1])
        folds = np.flatnonzero(needed & (slope <= 0))
        if len(folds):
            raise ValueError(
                f"coeffs {list(self.coeffs)} fold the image: the {self.model.value} radius stops growing at "
                f"{r[folds[0]]:.3f} (normalised), inside the image (its corners are at {corner:.3f})"
            )
        turns = np.flatnonzero(slope <= 0)
        last = turns[0] if len(turns) else len(r) - 1
        inverse = self.model is DistortionModel.INVERSE_BROWN_CONRADY  # its polynomial gives the undistorted radius
        object.__setattr__(self, "reach", float(mapped[last] if inverse else r[last]))

    def _check_maps_the_image_back(self) -> None:
        """Every pixel of the image's border and its centre, undistorted and projected again,
        must come back to itself (within ``ROUND_TRIP_PX``): coefficients no lens has (a k3 of
        1e100, a tangential 1e30: they pass the radial check and overflow) give no finite
        pixel or one far off, and so does a model whose iterative inverse does not converge.

        Raises:
            ValueError: naming the coefficients and the first pixel that does not come back.
        """
        us, vs = (0.0, self.width / 2, float(self.width)), (0.0, self.height / 2, float(self.height))
        pixels = np.array([(u, v) for u in us for v in vs])
        with np.errstate(all="ignore"):  # what overflows is what this finds
            x, y = self.normalised(pixels)
            back = self.project(np.stack([x, y, np.ones_like(x)], axis=-1))
            off = np.hypot(*(back - pixels).T)
        bad = np.flatnonzero(~(off <= ROUND_TRIP_PX))  # NaN counts as off
        if len(bad):
            (u, v), (bu, bv) = pixels[bad[0]], back[bad[0]]
            raise ValueError(
                f"coeffs {list(self.coeffs)} describe no lens over the {self.width}x{self.height} image: its pixel "
                f"({u:g}, {v:g}), undistorted and projected again, lands at ({bu:.4g}, {bv:.4g})"
            )

    @property
    def camera_matrix(self) -> FloatArray:
        """(3, 3) matrix K."""
        return np.array([[self.fx, 0, self.ppx], [0, self.fy, self.ppy], [0, 0, 1.0]])

    # -- projection -------------------------------------------------------------------------
    def project(self, p_camera: ArrayLike) -> FloatArray:
        """Pixels (..., 2) of camera-frame points (..., 3); points need z > 0, and with
        distortion to lie within the model's ``reach`` (NaN otherwise)."""
        p = np.asarray(p_camera, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(p[..., 2] > 0, p[..., 2], np.nan)
            x = p[..., 0] / z
            y = p[..., 1] / z
        if self.distorted:
            with np.errstate(invalid="ignore"):  # NaN compares False: it stays NaN
                beyond = x * x + y * y > self.reach * self.reach
            x, y = self._distort(np.where(beyond, np.nan, x), np.where(beyond, np.nan, y))
        return np.stack([x * self.fx + self.ppx, y * self.fy + self.ppy], axis=-1)

    def deproject(self, pixels: ArrayLike, depth_m: ArrayLike) -> FloatArray:
        """Camera-frame points (..., 3) of pixels (..., 2) at depths (...) along the z axis."""
        uv = np.asarray(pixels, dtype=np.float64)
        x, y = self.normalised(uv)
        z = np.asarray(depth_m, dtype=np.float64)
        return np.stack([x * z, y * z, np.broadcast_to(z, x.shape)], axis=-1)

    def normalised(self, pixels: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Undistorted normalised coordinates ``(x/z, y/z)`` of pixels (..., 2)."""
        uv = np.asarray(pixels, dtype=np.float64)
        x = (uv[..., 0] - self.ppx) / self.fx
        y = (uv[..., 1] - self.ppy) / self.fy
        if self.distorted:
            x, y = self._undistort(x, y)
        return x, y

    def _distort(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        k1, k2, p1, p2, k3 = self.coeffs
        r2 = x * x + y * y
        f = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
        if self.model is DistortionModel.BROWN_CONRADY:
            xd = x * f + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
            yd = y * f + 2 * p2 * x * y + p1 * (r2 + 2 * y * y)
            return xd, yd
        if self.model is DistortionModel.MODIFIED_BROWN_CONRADY:
            xf, yf = x * f, y * f
            return xf + 2 * p1 * xf * yf + p2 * (r2 + 2 * xf * xf), yf + 2 * p2 * xf * yf + p1 * (r2 + 2 * yf * yf)
        # inverse Brown-Conrady: invert the undistortion below by fixed-point iteration
        xd, yd = x.copy(), y.copy()
        for _ in range(_ITERATIONS):
            ux, uy = self._undistort(xd, yd)
            xd, yd = xd + (x - ux), yd + (y - uy)
        return xd, yd

    def _undistort(self, xd: FloatArray, yd: FloatArray) -> tuple[FloatArray, FloatArray]:
        k1, k2, p1, p2, k3 = self.coeffs
        if self.model is DistortionModel.INVERSE_BROWN_CONRADY:
            r2 = xd * xd + yd * yd
            f = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
            ux = xd * f + 2 * p1 * xd * yd + p2 * (r2 + 2 * xd * xd)
            uy = yd * f + 2 * p2 * xd * yd + p1 * (r2 + 2 * yd * yd)
            return ux, uy
        # Brown-Conrady (and modified): invert the distortion iteratively
        x, y = xd.copy(), yd.copy()
        for _ in range(_ITERATIONS):
            dx, dy = self._distort(x, y)
            x, y = x + (xd - dx), y + (yd - dy)
        return x, y

    # -- files ------------------------------------------------------------------------------
    @staticmethod
    def from_file(path: str | Path) -> CameraIntrinsics:
        """Read a ROS ``camera_info`` YAML (camera_calibration's layout), a flat
        RealSense-style YAML (``width, height, fx, fy, ppx, ppy, model, coeffs``), or a
        recorded folder's ``camera.yaml`` (the flat layout under ``intrinsics``)."""
        return CameraIntrinsics.from_section(load_yaml(path))

    @staticmethod
    def from_section(section: Section) -> CameraIntrinsics:
        if "intrinsics" in section:  # a recorded folder's camera.yaml
            return _from_flat(section.section("intrinsics"))
        if "camera_matrix" in section:
            return _from_camera_info(section)
        return _from_flat(section)

    def to_dict(self) -> dict[str, Any]:
        """The flat layout, as :meth:`from_section` reads it."""
        return {
            "width": self.width,
            "height": self.height,
            "fx": self.fx,
            "fy": self.fy,
            "ppx": self.ppx,
            "ppy": self.ppy,
            "model": self.model.value,
            "coeffs": list(self.coeffs),
        }

    def to_camera_info(self) -> dict[str, Any]:
        """ROS ``camera_info`` YAML (camera_calibration's layout), as :meth:`from_section` reads
        it: ``plumb_bob`` coefficients (zeros for a camera without distortion).

        Raises:
            ValueError: a distortion that camera_info's plumb_bob cannot hold (RealSense's
                inverse or modified Brown-Conrady with coefficients), with the model.
        """
        if any(self.coeffs) and self.model is not DistortionModel.BROWN_CONRADY:
            raise ValueError(f"camera_info has no {self.model.value} distortion (coefficients {list(self.coeffs)})")
        k = [self.fx, 0.0, self.ppx, 0.0, self.fy, self.ppy, 0.0, 0.0, 1.0]
        p = [self.fx, 0.0, self.ppx, 0.0, 0.0, self.fy, self.ppy, 0.0, 0.0, 0.0, 1.0, 0.0]
        return {
            "image_width": self.width,
            "image_height": self.height,
            "camera_name": "camera",
            "camera_matrix": {"rows": 3, "cols": 3, "data": k},
            "distortion_model": "plumb_bob",
            "distortion_coefficients": {"rows": 1, "cols": 5, "data": list(self.coeffs)},
            "rectification_matrix": {"rows": 3, "cols": 3, "data": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]},
            "projection_matrix": {"rows": 3, "cols": 4, "data": p},
        }


def _model(section: Section, key: str, default: str) -> DistortionModel:
    name = section.text(key, default).lower()
    if name not in _MODEL_ALIASES or _MODEL_ALIASES[name] is None:
        known = ", ".join(k for k, v in _MODEL_ALIASES.items() if v is not None)
        raise section.error(key, f"a distortion model ({known})", name)
    model = _MODEL_ALIASES[name]
    assert model is not None
    return model


def _coeffs(section: Section, key: str, values: Any) -> tuple[float, float, float, float, float]:
    if not isinstance(values, list | tuple) or len(values) not in (4, 5):
        raise section.error(key, "4 or 5 distortion coefficients (k1 k2 p1 p2 [k3])", values)
    coeffs = [float(v) for v in values] + [0.0] * (5 - len(values))
    return coeffs[0], coeffs[1], coeffs[2], coeffs[3], coeffs[4]


def _build(section: Section, **kwargs: Any) -> CameraIntrinsics:
    try:
        return CameraIntrinsics(**kwargs)
    except ValueError as exc:
        raise ConfigError(section.source, section.path, f"valid intrinsics ({exc})", at=section.where()) from exc


def _from_flat(s: Section) -> CameraIntrinsics:
    coeffs = _coeffs(s, "coeffs", list(s.numbers("coeffs", default=[0.0] * 5)))
    intrinsics = _build(
        s,
        width=s.integer("width", min=1),
        height=s.integer("height", min=1),
        fx=s.number("fx", exclusive_min=True, min=0),
        fy=s.number("fy", exclusive_min=True, min=0),
        ppx=s.number("ppx"),
        ppy=s.number("ppy"),
        model=_model(s, "model", "none"),
        coeffs=coeffs,
    )
    s.done()
    return intrinsics


def _matrix(s: Section, key: str, rows: int, cols: int | None) -> list[float]:
    m = s.section(key)
    data = m.numbers("data")
    got_rows = m.integer("rows", rows)
    got_cols = m.integer("cols", cols if cols is not None else len(data))
    if got_rows != rows or (cols is not None and got_cols != cols):
        raise m.error("rows", f"a {rows}x{cols} matrix", f"{got_rows}x{got_cols}")
    if len(data) != got_rows * got_cols:
        raise m.error("data", f"{got_rows * got_cols} numbers", len(data))
    m.done()
    return list(data)


def _from_camera_info(s: Section) -> CameraIntrinsics:
    k = _matrix(s, "camera_matrix", 3, 3)
    if (k[1], k[3], k[6], k[7], k[8]) != (0, 0, 0, 0, 1):
        raise s.error("camera_matrix", "a pinhole K [fx, 0, cx, 0, fy, cy, 0, 0, 1] (no skew)", k)
    d = _matrix(s, "distortion_coefficients", 1, None) if "distortion_coefficients" in s else []
    model = _model(s, "distortion_model", "plumb_bob")
    for optional in ("camera_name", "rectification_matrix", "projection_matrix"):
        s.raw(optional, None)
    if model is DistortionModel.BROWN_CONRADY and len(d) not in (0, 4, 5):
        raise s.error("distortion_coefficients", "4 or 5 plumb_bob coefficients", len(d))
    intrinsics = _build(
        s,
        width=s.integer("image_width", min=1),
        height=s.integer("image_height", min=1),
        fx=k[0],
        fy=k[4],
        ppx=k[2],
        ppy=k[5],
        model=model if d and any(d) else DistortionModel.NONE,
        coeffs=_coeffs(s, "distortion_coefficients", d or [0.0] * 5),
    )
    s.done()
    return intrinsics
