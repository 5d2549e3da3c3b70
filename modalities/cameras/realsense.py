"""Intel RealSense cameras through pyrealsense2: colour and depth streams, depth aligned to
colour, intrinsics and depth scale read from the device."""

from __future__ import annotations

from typing import Any

import numpy as np

from modalities.cameras import CameraError, RgbdFrame
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CAMERA_FRAME, CameraIntrinsics, DistortionModel

# pyrealsense2's distortion names -> ours
_MODELS = {
    "none": DistortionModel.NONE,
    "brown_conrady": DistortionModel.BROWN_CONRADY,
    "inverse_brown_conrady": DistortionModel.INVERSE_BROWN_CONRADY,
    "modified_brown_conrady": DistortionModel.MODIFIED_BROWN_CONRADY,
}


def _import() -> Any:
    try:
        import pyrealsense2 as rs
    except ImportError as e:
        raise CameraError(
            "the RealSense camera needs pyrealsense2 (pip install pyrealsense2; Debian: apt install libusb-1.0-0)"
        ) from e
    return rs


def intrinsics_from_device(rs_intrinsics: Any) -> CameraIntrinsics:
    """Our intrinsics from a ``pyrealsense2.intrinsics``."""
    model = str(rs_intrinsics.model).split(".")[-1].lower()
    if model not in _MODELS:
        raise CameraError(f"RealSense distortion model {model!r} is not supported ({', '.join(_MODELS)})")
    c = [float(v) for v in rs_intrinsics.coeffs]
    if len(c) != 5:
        raise CameraError(f"RealSense intrinsics have {len(c)} distortion coefficients, expected 5")
    return CameraIntrinsics(
        width=int(rs_intrinsics.width), height=int(rs_intrinsics.height), fx=float(rs_intrinsics.fx),
        fy=float(rs_intrinsics.fy), ppx=float(rs_intrinsics.ppx), ppy=float(rs_intrinsics.ppy),
        model=_MODELS[model], coeffs=(c[0], c[1], c[2], c[3], c[4]),
    )  # fmt: skip


class RealSenseCamera:
    """The :class:`~modalities.cameras.Camera` on the first (or the named) RealSense device.

    Raises:
        CameraError: pyrealsense2 is missing, no device is connected (or not the serial
            asked for), or the streams cannot start at the asked size.
    """

    def __init__(self, width: int = 1280, height: int = 720, fps: int = 30, serial: str | None = None,
                 frame_id: str = CAMERA_FRAME, timeout_ms: int = 1000) -> None:  # fmt: skip
        rs = _import()
        devices = [d.get_info(rs.camera_info.serial_number) for d in rs.context().query_devices()]
        if not devices:
            raise CameraError("no RealSense device is connected (check the USB 3 cable, and `rs-enumerate-devices`)")
        if serial is not None and serial not in devices:
            raise CameraError(f"no RealSense device with serial {serial}; connected: {', '.join(devices)}")
        self.rs, self.frame_id, self.timeout_ms = rs, frame_id, timeout_ms
        config = rs.config()
        if serial is not None:
            config.enable_device(serial)
        config.enable_stream(rs.stream.color, width, height, rs.format.rgb8, fps)
        config.enable_stream(rs.stream.depth, width, height, rs.format.z16, fps)
        self.pipeline = rs.pipeline()
        try:
            profile = self.pipeline.start(config)
        except RuntimeError as e:
            raise CameraError(f"RealSense: cannot start {width}x{height} at {fps} fps ({e})") from e
        self.depth_scale_m = float(profile.get_device().first_depth_sensor().get_depth_scale())
        color = profile.get_stream(rs.stream.color).as_video_stream_profile()
        self.intrinsics = intrinsics_from_device(color.get_intrinsics())
        self.align = rs.align(rs.stream.color)

    def read(self) -> RgbdFrame | None:
        try:
            frames = self.pipeline.wait_for_frames(self.timeout_ms)
        except RuntimeError as e:
            raise CameraError(f"RealSense: no frame within {self.timeout_ms} ms ({e})") from e
        aligned = self.align.process(frames)
        color, depth = aligned.get_color_frame(), aligned.get_depth_frame()
        if not color or not depth:
            return None
        return RgbdFrame(
            float(color.get_timestamp()) / 1000.0,
            np.asanyarray(color.get_data()).copy(),
            DepthImage(np.asanyarray(depth.get_data()).copy(), self.depth_scale_m),
        )

    def close(self) -> None:
        self.pipeline.stop()
