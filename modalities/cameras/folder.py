"""Recorded RGB-D folders: what ``python -m app record`` writes and ``--camera folder:DIR``
plays back.

Layout::

    DIR/camera.yaml     intrinsics (flat layout), depth_scale_m, frame_id
    DIR/frames.csv      index,stamp_s   (one row per frame)
    DIR/color/000000.png    colour (8-bit, 3 channels; or 1, grey)
    DIR/depth/000000.png    depth aligned to colour (16-bit, units of depth_scale_m; 0 = none)
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import yaml

from modalities.cameras import CameraError, RgbdFrame
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CAMERA_FRAME, CameraIntrinsics
from modalities.schema import ConfigError, load_yaml


class FolderCamera:
    """Plays a recorded folder back, frame by frame, with the recorded stamps.

    Raises:
        CameraError: the folder, ``camera.yaml`` or ``frames.csv`` is missing or malformed;
            a frame's images are missing or do not match the intrinsics (when read).
    """

    def __init__(self, folder: str | Path, loop: bool = False, paced: bool = False,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:  # fmt: skip
        """``paced``: ``read`` waits (``sleep``, seconds) until each frame's time has come on
        ``clock`` (its stamp after the first's), as the camera gave them; otherwise frames
        come as fast as they are read."""
        self.folder = Path(folder)
        self.paced, self.clock, self.sleep = paced, clock, sleep
        self._started: float | None = None
        if not (self.folder / "camera.yaml").is_file():
            raise CameraError(f"{self.folder}: not a recorded folder (no camera.yaml)")
        try:
            top = load_yaml(self.folder / "camera.yaml")
            self.intrinsics = CameraIntrinsics.from_section(top.section("intrinsics"))
            self.depth_scale_m = top.number("depth_scale_m", 0.001, min=0.0, exclusive_min=True)
            self.frame_id = top.text("frame_id", CAMERA_FRAME)
            top.done()
        except ConfigError as e:
            raise CameraError(str(e)) from e
        self.stamps = self._stamps()
        self.loop = loop
        self._next = 0

    def _stamps(self) -> list[tuple[int, float]]:
        path = self.folder / "frames.csv"
        if not path.is_file():
            raise CameraError(f"{path}: missing (index,stamp_s per frame)")
        rows = []
        with path.open(newline="") as f:
            for line, row in enumerate(csv.DictReader(f), start=2):
                try:
                    rows.append((int(row["index"]), float(row["stamp_s"])))
                except (KeyError, TypeError, ValueError):
                    raise CameraError(f"{path}:{line}: expected index,stamp_s, got {row}") from None
        return rows

    def __len__(self) -> int:
        return len(self.stamps)

    def read(self) -> RgbdFrame | None:
        if self._next >= len(self.stamps):
            if not self.loop or not self.stamps:
                return None
            self._next = 0
        index, stamp = self.stamps[self._next]
        self._next += 1
        if self.paced:
            if self._started is None or self._next == 1:
                self._started = self.clock() - (stamp - self.stamps[0][1])
            wait = self._started + (stamp - self.stamps[0][1]) - self.clock()
            if wait > 0:
                self.sleep(wait)
        color_path = self.folder / "color" / f"{index:06d}.png"
        depth_path = self.folder / "depth" / f"{index:06d}.png"
        color = cv2.imread(str(color_path), cv2.IMREAD_COLOR)
        depth = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
        if color is None:
            raise CameraError(f"{color_path}: missing or not an image")
        if depth is None or depth.dtype != np.uint16 or depth.ndim != 2:
            raise CameraError(f"{depth_path}: missing or not a 16-bit single-channel PNG")
        size = (self.intrinsics.width, self.intrinsics.height)
        for path, image in ((color_path, color), (depth_path, depth)):
            if (image.shape[1], image.shape[0]) != size:
                raise CameraError(f"{path}: {image.shape[1]}x{image.shape[0]}, the intrinsics say {size[0]}x{size[1]}")
        rgb = np.ascontiguousarray(color[:, :, ::-1], dtype=np.uint8)
        return RgbdFrame(stamp, rgb, DepthImage(depth, self.depth_scale_m))

    def close(self) -> None:
        pass


class FolderRecorder:
    """Writes frames into a folder that :class:`FolderCamera` plays back.

    ``grey``: colour frames stored as one grey channel (a third of the size; they play back
    as colour with three equal channels); ``png_compression``: zlib's level, 0-9 (9: smallest,
    slowest)."""

    def __init__(self, folder: str | Path, intrinsics: CameraIntrinsics, depth_scale_m: float,
                 frame_id: str = CAMERA_FRAME, grey: bool = False,
                 png_compression: int = 1) -> None:  # fmt: skip
        if not 0 <= png_compression <= 9:
            raise ValueError(f"png_compression must be 0-9, got {png_compression}")
        self.grey, self._png = grey, [cv2.IMWRITE_PNG_COMPRESSION, png_compression]
        self.folder = Path(folder)
        if (self.folder / "frames.csv").exists():
            raise CameraError(f"{self.folder}: already holds a recording; choose another folder")
        (self.folder / "color").mkdir(parents=True, exist_ok=True)
        (self.folder / "depth").mkdir(exist_ok=True)
        camera = {"intrinsics": intrinsics.to_dict(), "depth_scale_m": depth_scale_m, "frame_id": frame_id}
        (self.folder / "camera.yaml").write_text(yaml.safe_dump(camera, sort_keys=False), encoding="utf-8")
        self._csv = (self.folder / "frames.csv").open("w", newline="")
        self._csv.write("index,stamp_s\n")
        self.count = 0

    def write(self, frame: RgbdFrame) -> None:
        name = f"{self.count:06d}.png"
        color = frame.color_rgb[:, :, 0] if self.grey else frame.color_rgb[:, :, ::-1]
        ok = cv2.imwrite(str(self.folder / "color" / name), np.ascontiguousarray(color), self._png)
        ok &= cv2.imwrite(str(self.folder / "depth" / name), np.asarray(frame.depth.data, dtype=np.uint16), self._png)
        if not ok:
            raise CameraError(f"{self.folder}: could not write frame {self.count}")
        self._csv.write(f"{self.count},{frame.stamp:.6f}\n")
        self._csv.flush()
        self.count += 1

    def close(self) -> None:
        self._csv.close()
