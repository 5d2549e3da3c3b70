"""Camera sources: recorded folders (write, play back, errors) and the RealSense adapter's
checks that need no device."""

import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from app.runtime.cameras import open_camera
from modalities.cameras import CameraError, RgbdFrame
from modalities.cameras.folder import FolderCamera, FolderRecorder
from modalities.cameras.realsense import intrinsics_from_device
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics, DistortionModel

from .conftest import ROOT

INTRINSICS = CameraIntrinsics(64, 48, 50.0, 50.0, 32.0, 24.0)


def _frames(n):
    rng = np.random.default_rng(0)
    for i in range(n):
        color = rng.integers(0, 255, (48, 64, 3), dtype=np.uint8)
        depth = rng.integers(0, 3000, (48, 64), dtype=np.uint16)
        yield RgbdFrame(10.0 + i / 30, color, DepthImage(depth, 0.001))


def test_a_recorded_folder_plays_back_exactly(tmp_path):
    recorder = FolderRecorder(tmp_path / "rec", INTRINSICS, 0.001, "cam")
    written = list(_frames(3))
    for f in written:
        recorder.write(f)
    recorder.close()
    camera = open_camera(f"folder:{tmp_path / 'rec'}")
    assert camera.intrinsics == INTRINSICS and camera.frame_id == "cam" and len(camera) == 3
    for f in written:
        got = camera.read()
        assert got.stamp == pytest.approx(f.stamp, abs=1e-6)
        np.testing.assert_array_equal(got.color_rgb, f.color_rgb)
        np.testing.assert_array_equal(got.depth.data, f.depth.data)
    assert camera.read() is None
    with pytest.raises(CameraError, match="already holds a recording"):
        FolderRecorder(tmp_path / "rec", INTRINSICS, 0.001)


def test_a_grey_recording_plays_back_as_colour_and_loops(tmp_path):
    import cv2

    recorder = FolderRecorder(tmp_path / "rec", INTRINSICS, 0.001, grey=True, png_compression=9)
    written = [RgbdFrame(f.stamp, np.repeat(f.color_rgb[..., :1], 3, axis=2), f.depth) for f in _frames(2)]
    for f in written:
        recorder.write(f)
    recorder.close()
    assert cv2.imread(str(tmp_path / "rec/color/000000.png"), cv2.IMREAD_UNCHANGED).ndim == 2  # one channel kept
    camera = open_camera(f"folder:{tmp_path / 'rec'}", loop=True)
    for f in [*written, *written]:  # once through, and again
        np.testing.assert_array_equal(camera.read().color_rgb, f.color_rgb)
    with pytest.raises(ValueError, match="png_compression"):
        FolderRecorder(tmp_path / "other", INTRINSICS, 0.001, png_compression=12)


def test_folder_errors_name_the_file(tmp_path):
    with pytest.raises(CameraError, match=r"no camera\.yaml"):
        FolderCamera(tmp_path)
    recorder = FolderRecorder(tmp_path / "rec", INTRINSICS, 0.001)
    recorder.write(next(_frames(1)))
    recorder.close()
    (tmp_path / "rec" / "depth" / "000000.png").unlink()
    camera = FolderCamera(tmp_path / "rec")
    with pytest.raises(CameraError, match=r"depth/000000.png: missing"):
        camera.read()
    (tmp_path / "rec" / "frames.csv").write_text("index,stamp_s\nx,1\n")
    with pytest.raises(CameraError, match=r"frames.csv:2"):
        FolderCamera(tmp_path / "rec")
    with pytest.raises(CameraError, match="unknown camera"):
        open_camera("webcam")


def test_realsense_intrinsics_convert_and_a_missing_device_is_a_clear_error():
    fake = SimpleNamespace(width=1280, height=720, fx=920.0, fy=921.0, ppx=640.5, ppy=360.5,
                           model="distortion.inverse_brown_conrady", coeffs=[0.1, 0, 0, 0, 0])  # fmt: skip
    got = intrinsics_from_device(fake)
    assert got.model is DistortionModel.INVERSE_BROWN_CONRADY and got.coeffs[0] == 0.1 and got.fx == 920.0
    result = subprocess.run([sys.executable, "-m", "app", "record", "--camera", "realsense", "--out", "/tmp/x"],
                            cwd=ROOT, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert result.returncode == 2
    assert "pyrealsense2" in result.stderr or "no RealSense device" in result.stderr


def test_paced_playback_keeps_the_recorded_timing(tmp_path):
    recorder = FolderRecorder(tmp_path / "rec", INTRINSICS, 0.001)
    for i, f in enumerate(_frames(3)):
        recorder.write(RgbdFrame(5.0 + 0.15 * i, f.color_rgb, f.depth))
    recorder.close()
    now, waits = [100.0], []

    def sleep(s):  # a manual clock: waiting moves it on
        waits.append(s)
        now[0] += s

    camera = FolderCamera(tmp_path / "rec", paced=True, clock=lambda: now[0], sleep=sleep)
    stamps = [camera.read().stamp for _ in range(3)]
    assert stamps == pytest.approx([5.0, 5.15, 5.3])
    assert waits == pytest.approx([0.15, 0.15])  # each frame 0.15 s after the one before, as recorded
    waits.clear()
    fast = FolderCamera(tmp_path / "rec", clock=lambda: now[0], sleep=sleep)
    assert [fast.read().stamp for _ in range(3)] == pytest.approx([5.0, 5.15, 5.3])
    assert waits == []  # unpaced: as fast as they are read
