"""The sample data in config/samples/ is what the code makes now, and the pictures drawn on it
show what was seen."""

import subprocess
import sys

import cv2
import numpy as np
import pytest

from app.runtime.annotation import ARM_COLOURS, BOARD
from app.sim import samples

from .conftest import ROOT

pytestmark = pytest.mark.slow  # whole sessions and processes: make test, not make check

S = ROOT / "config" / "samples"


def app(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_the_samples_are_current():
    """Regenerated from the simulator and espeak-ng, byte for byte (run `python -m app
    samples` after changing what makes them)."""
    import shutil

    if shutil.which("espeak-ng") is None:
        pytest.skip("espeak-ng is not installed")
    assert samples.differences() == []


def test_the_generator_makes_the_files_it_says_it_makes():
    have = {p.relative_to(S).as_posix() for p in S.rglob("*") if p.is_file()}
    assert have == samples.expected_files()


def test_a_changed_sample_is_named(tmp_path):
    import shutil

    if shutil.which("espeak-ng") is None:
        pytest.skip("espeak-ng is not installed")
    copy = tmp_path / "samples"
    shutil.copytree(S, copy)
    (copy / "workplane.yaml").write_text((copy / "workplane.yaml").read_text().replace("aruco_depth", "corners"))
    (copy / "voice" / "stop.wav").unlink()
    (copy / "notes.txt").write_text("mine")
    assert samples.differences(copy) == ["voice/stop.wav: missing", "notes.txt: not made by the generator",
                                         "workplane.yaml: differs"]  # fmt: skip


def test_what_another_librarys_rounding_changes_is_still_current(tmp_path):
    """Content within the tolerances is the same sample; beyond them it is not."""
    import shutil

    image, depth = cv2.imread(str(S / "session/color/000000.png"), cv2.IMREAD_UNCHANGED), tmp_path / "d.png"
    for delta, expected in ((samples.PIXEL_TOLERANCE, True), (samples.PIXEL_TOLERANCE + 1, False)):
        shifted = np.clip(image.astype(int) + delta, 0, 255).astype(np.uint8)
        cv2.imwrite(str(tmp_path / "c.png"), shifted)
        assert samples.same(S / "session/color/000000.png", tmp_path / "c.png") is expected
    shutil.copy(S / "pointing/depth.png", depth)
    assert samples.same(S / "pointing/depth.png", depth)
    text = (S / "workplane.yaml").read_text()
    (tmp_path / "w.yaml").write_text(text.replace("planarity_rms_m: ", "planarity_rms_m: 0.000001 + ", 1))
    assert not samples.same(S / "workplane.yaml", tmp_path / "w.yaml")  # not a number any more
    assert samples._close({"a": [1.0, 2.0]}, {"a": [1.0 + 5e-6, 2.0]})
    assert not samples._close({"a": [1.0, 2.0]}, {"a": [1.001, 2.0]})
    assert not samples._close({"a": 1.0}, {"b": 1.0})


def test_the_samples_stay_small():
    size = sum(p.stat().st_size for p in S.rglob("*") if p.is_file())
    assert size < 3e6, f"{size / 1e6:.1f} MB"


def _near(image, uv, colour, radius=12):
    """Whether a pixel of ``colour`` (BGR, within 40 per channel) lies within ``radius`` of ``uv``."""
    u, v = round(uv[0]), round(uv[1])
    patch = image[v - radius : v + radius + 1, u - radius : u + radius + 1].astype(int)
    return bool(np.any(np.all(np.abs(patch - np.array(colour)) <= 40, axis=-1)))


def test_calibrate_annotate_outlines_the_markers_it_found(tmp_path, cell):
    out = tmp_path / "aruco.png"
    result = app("calibrate", "aruco", "--image", str(S / "session/color/000000.png"), "--depth",
                 str(S / "session/depth/000000.png"), "--intrinsics", str(S / "camera_info.yaml"), "--annotate",
                 str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    drawn = cv2.imread(str(out))
    plain = cv2.imread(str(S / "session/color/000000.png"))
    assert drawn.shape == plain.shape
    from modalities.calibration import detect_markers

    markers = detect_markers(plain, cell.board.marker_dictionary)
    for marker_id in cell.board.marker_ids:  # each corner marker's outline is drawn in the board's green
        corner = markers[marker_id][0]
        assert _near(drawn, corner, BOARD, 4), marker_id
    assert "picture: " in result.stdout


def test_point_annotate_draws_each_hit_in_its_arms_colour(tmp_path, cell):
    out = tmp_path / "point.png"
    result = app("point", "--workplane", str(S / "workplane.yaml"), "--intrinsics", str(S / "camera_info.yaml"),
                 "--depth", str(S / "pointing/depth.png"), "--keypoints", str(S / "pointing/keypoints.json"),
                 "--layout", "body25", "--color", str(S / "pointing/color.png"), "--annotate", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    drawn = cv2.imread(str(out))
    to_pixel = cell.camera.intrinsics.project
    for aim in (samples.OPERATOR_AIM, samples.BYSTANDER_AIM):  # both right arms hit near where they aimed
        uv = to_pixel(cell.camera.camera_from_workplane.apply([aim[0], aim[1], 0.0]))
        assert _near(drawn, uv, ARM_COLOURS["right"], 14), aim
    assert not _near(cv2.imread(str(S / "pointing/color.png")), uv, ARM_COLOURS["right"], 14)


def test_calibrate_operator_annotate_draws_each_target_and_only_the_calibrated_arm(tmp_path, cell):
    out = tmp_path / "operator.png"
    result = app("calibrate", "operator", "--name", "t", "--sim", "--hand", "right", "--out",
                 str(tmp_path / "t.yaml"), "--annotate", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    drawn = cv2.imread(str(out))
    body = drawn[160:]  # below the legend
    assert np.any(np.all(np.abs(body.astype(int) - ARM_COLOURS["right"]) <= 30, axis=-1))
    assert not np.any(np.all(np.abs(body.astype(int) - ARM_COLOURS["left"]) <= 30, axis=-1))
    row = 26  # the legend's fourth line: the corrected gesture's dot, in the arm's colour as on the board
    assert _near(drawn, (8 + 24, 8 + 8 + 3 * row + row // 2), ARM_COLOURS["right"], 3)


def test_samples_never_overwrite_a_folder_that_is_not_one(tmp_path):
    (tmp_path / "mine.txt").write_text("mine")
    result = app("samples", "--out", str(tmp_path))
    assert result.returncode == 2 and "holds files the samples do not (mine.txt)" in result.stderr
    assert (tmp_path / "mine.txt").read_text() == "mine" and len(result.stderr.strip().splitlines()) == 1
    stale = app("samples", "--out", str(tmp_path / "none"), "--check")
    assert stale.returncode == 1 and "voice/stop.wav: missing" in stale.stdout


def test_point_pictures_labels_lie_over_every_ray_and_name_the_object_hit(cell):
    """Found looking at point.png: the bystander's ray crossed the operator's 'left: ...'
    label, and a hit's label did not say what lies there."""
    from app.runtime.annotation import FONT, _nearest, draw_pointing, px
    from modalities.geometry.depth import DepthImage
    from modalities.keypoints import read_openpose_json
    from modalities.workplane import Workplane

    image = cv2.imread(str(S / "pointing/color.png"))
    depth = DepthImage(cv2.imread(str(S / "pointing/depth.png"), cv2.IMREAD_UNCHANGED), cell.camera.depth_scale_m)
    workplane = Workplane.load(S / "workplane.yaml")
    poses = read_openpose_json(S / "pointing/keypoints.json", "body25")
    frame, drawn = draw_pointing(image, cell, workplane, cell.camera.intrinsics, depth, poses)
    dropped = [(person, arm, s) for person in frame.people for arm, s in person.arms.items() if s.dropped is not None]
    assert dropped
    for _, arm, sample in dropped:  # each reason's box: dark, white text, no ray's colour drawn over it
        at = px(cell.camera.intrinsics, sample.through_camera)
        (w, h), base = cv2.getTextSize(f"{arm}: {sample.dropped.value}", FONT, 0.45, 1)
        box = drawn[at[1] + 4 : at[1] + 4 + h + base + 6, at[0] + 8 : at[0] + 8 + w + 6].astype(int)
        assert not np.any(np.all(np.abs(box - ARM_COLOURS["right"]) <= 40, axis=-1)), (arm, at)
    objects = [(o.id, o.class_id, o.at) for o in cell.objects]
    hits = [s.hit_workplane[:2] for person in frame.people for s in person.arms.values() if s.hit_workplane]
    named = {_nearest(objects, tuple(h), cell.snap.radius_m) for h in hits}
    assert ": bb1 (big bolt)" in named  # the operator's hit: at the big bolt they aimed at
    assert _nearest(objects, (5.0, 5.0), cell.snap.radius_m) == ""  # nothing near: no name
