"""Choosing a camera source from the command line: ``realsense``, ``folder:DIR`` or ``sim``."""

from __future__ import annotations

from modalities.cameras import Camera, CameraError


def open_camera(spec: str, width: int = 1280, height: int = 720, fps: int = 30, paced: bool = False,
                loop: bool = False) -> Camera:  # fmt: skip
    """The camera ``spec`` names (``realsense[:SERIAL]`` or ``folder:DIR``; ``paced``: a
    recording plays at the pace it was recorded; ``loop``: over and over).

    Raises:
        CameraError: an unknown spec, or the source cannot be opened.
    """
    kind, _, arg = spec.partition(":")
    if kind == "realsense":
        from modalities.cameras.realsense import RealSenseCamera

        return RealSenseCamera(width, height, fps, serial=arg or None)
    if kind == "folder" and arg:
        from modalities.cameras.folder import FolderCamera

        return FolderCamera(arg, loop=loop, paced=paced)
    raise CameraError(f"unknown camera {spec!r}: expected realsense[:SERIAL] or folder:DIR")
