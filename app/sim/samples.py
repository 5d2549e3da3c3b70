"""The sample data in ``config/samples/``: files to try every command on, made by this project's
own simulator (the default cell's camera, board, operator and bystander) and espeak-ng.

``python -m app samples`` writes them again; ``python -m app samples --check`` (and a test)
regenerates them into a scratch folder and names every file that is no longer what the code
makes. Everything is seeded, so the bytes are the same on every run of the same code.

What is made ("Try every command on the sample data" in ``app/cli/README.md`` uses each file):

- ``camera_info.yaml``: the camera's intrinsics in ROS ``camera_info`` layout;
- ``session/``: a recorded RGB-D folder (what ``record`` writes and ``--camera folder:DIR``
  plays): twelve 1280x720 frames at 10 Hz (rendered, without a sensor's noise) of the board
  with its four corner markers and three ArUco-tagged objects on it (marker 9 a screwdriver,
  1 a big bolt, 5 a small bolt); nobody in view, since the simulator renders no person a pose
  estimator would take for one;
- ``workplane.yaml``: the workplane ``calibrate aruco`` gives on the session's first three
  frames;
- ``pointing/``: one RGB-D frame with two people (the operator, right arm at the big bolt;
  a bystander, right arm at the small bolt), their OpenPose BODY_25 keypoints
  (``keypoints.json``), the colour image with their silhouettes, and ``annotated.png``: what
  ``point --annotate`` draws on it (each arm's ray shoulder -> wrist -> board; the landing page's
  picture);
- ``person.jpg``: a photograph of a person (scikit-image's ``astronaut``, a NASA picture in
  the public domain) on a 1280x720 canvas, for ``pose``;
- ``voice/``: command WAVs (16 kHz, espeak-ng en-us) and ``voice/index.tsv`` (file, what it
  says).
"""

from __future__ import annotations

import filecmp
import json
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml
from numpy.typing import NDArray

from app.cell import CellConfig
from app.sim.camera import SimulatedCamera
from app.sim.operator import skeleton
from modalities.cameras import RgbdFrame
from modalities.cameras.folder import FolderRecorder
from modalities.keypoints import layout, openpose_json

ROOT = Path(__file__).resolve().parents[2]
FOLDER = ROOT / "config" / "samples"
SEED = 16

TAGS = ((9, (0.40, 0.10)), (1, (0.25, 0.32)), (5, (0.55, 0.20)))  # (marker id, workplane x, y)
FRAMES = 12
PERIOD_S = 0.1
COLOUR_BLUR_PX = 0.8  # a lens's softness; no colour noise: it would make each frame 300 KB instead of 30
POINTING_DEPTH_NOISE_M = 0.001
OPERATOR_AIM = (0.25, 0.32)  # the big bolt
BYSTANDER_AT, BYSTANDER_AIM = (0.95, 0.90), (0.55, 0.20)  # beside the operator, at the small bolt
PHRASES = {
    "give_me_the_screwdriver.wav": "give me the screwdriver",
    "pick_the_big_bolt.wav": "pick the big bolt",
    "place_it_in_the_left_area.wav": "place it in the left area",
    "stop.wav": "stop",
}
PHOTO_QUALITY = 90  # JPEG
WORDS_PER_MINUTE = 160  # the cell's own voice's pace
CALIBRATION_FRAMES = 3


def _camera(cell: CellConfig) -> SimulatedCamera:
    m = cell.camera
    return SimulatedCamera(m.intrinsics, m.camera_from_workplane, m.depth_scale_m)


def _write_png(path: Path, image: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), image, [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise OSError(f"{path}: could not write the image")


def write_session(folder: Path, cell: CellConfig) -> None:
    """The recorded folder: the board and the tagged objects. Grey frames (one channel) keep
    the folder small; the camera reads them as colour."""
    camera = _camera(cell)
    recorder = FolderRecorder(folder, cell.camera.intrinsics, cell.camera.depth_scale_m, cell.camera.frame, grey=True,
                              png_compression=9)  # fmt: skip
    table = camera.table_image()
    for i in range(FRAMES):
        grey = camera.render_board(cell.board, tags=TAGS, blur_px=COLOUR_BLUR_PX)
        recorder.write(RgbdFrame(round(i * PERIOD_S, 6), np.ascontiguousarray(grey[..., ::-1]), table))
    recorder.close()


def write_workplane(folder: Path, cell: CellConfig) -> None:
    """What ``calibrate aruco`` makes of the session's first frames (with their depth), read
    back as ``--camera folder:DIR`` reads them."""
    from modalities.calibration import corners_of_board
    from modalities.cameras.folder import FolderCamera
    from modalities.workplane import Workplane

    camera = FolderCamera(folder / "session")
    frames = [camera.read() for _ in range(CALIBRATION_FRAMES)]
    images = [np.ascontiguousarray(f.color_rgb[..., ::-1]) for f in frames if f is not None]
    depths = [f.depth for f in frames if f is not None]
    found = corners_of_board(cell.board, images, camera.intrinsics, depths=depths)
    Workplane.from_corners(found.corners_camera, source="aruco_depth", camera_frame=cell.camera.frame).save(
        folder / "workplane.yaml"
    )


def write_pointing(folder: Path, cell: CellConfig, rng: np.random.Generator) -> None:
    """One frame with the operator and a bystander pointing: depth, keypoints, colour."""
    import dataclasses

    camera = _camera(cell)
    body = cell.operator
    bystander = dataclasses.replace(body, position=BYSTANDER_AT)
    people = [skeleton(body, {"right": OPERATOR_AIM}), skeleton(bystander, {"right": BYSTANDER_AIM})]
    table = camera.table_depth_m(np.float64)
    depth_m = np.fmin.reduce([camera.render_depth(joints, exact=True).data for joints in people])  # nearest wins
    noisy = depth_m + POINTING_DEPTH_NOISE_M * rng.standard_normal(depth_m.shape)
    units = np.clip(np.rint(np.nan_to_num(noisy, nan=0.0) / cell.camera.depth_scale_m), 0, 65535)
    _write_png(folder / "depth.png", units.astype(np.uint16))
    body25 = layout("body25")
    poses = [camera.keypoints(joints, body25, noise_px=1.0, rng=rng, person_id=i) for i, joints in enumerate(people)]
    poses = camera.hide_occluded(
        [(pose, camera.projected(joints, body25)) for pose, joints in zip(poses, people, strict=True)]
    )
    (folder / "keypoints.json").write_text(json.dumps(openpose_json(poses)) + "\n", encoding="utf-8")
    grey = camera.render_board(cell.board, tags=TAGS, blur_px=COLOUR_BLUR_PX)[..., 0]
    _write_png(folder / "color.png", silhouettes(grey, depth_m, table))


def write_pointing_picture(folder: Path, cell: CellConfig) -> None:
    """``pointing/annotated.png``: the pointing frame read back from its files and drawn as
    ``point --annotate`` draws it (the same function)."""
    from app.runtime.annotation import draw_pointing
    from app.runtime.images import read_color, read_depth, write_image
    from modalities.geometry.intrinsics import CameraIntrinsics
    from modalities.keypoints import read_openpose_json
    from modalities.workplane import Workplane

    intrinsics = CameraIntrinsics.from_file(folder / "camera_info.yaml")
    depth = read_depth(folder / "pointing" / "depth.png", cell.camera.depth_scale_m, intrinsics)
    poses = read_openpose_json(folder / "pointing" / "keypoints.json", "body25")
    image = read_color(folder / "pointing" / "color.png", intrinsics)
    _, picture = draw_pointing(image, cell, Workplane.load(folder / "workplane.yaml"), intrinsics, depth, poses)
    write_image(folder / "pointing" / "annotated.png", picture)


def silhouettes(grey: NDArray[np.uint8], depth_m: NDArray[np.floating], table_m: NDArray[np.floating]) -> NDArray[
        np.uint8]:  # fmt: skip
    """The colour image with the people painted in: a shirt's blue, darker the nearer the
    camera, wherever the depth is more than 2 cm in front of the table."""
    image = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR).astype(np.float64)
    person = np.nan_to_num(table_m - depth_m, nan=0.0) > 0.02
    shade = np.clip((np.nan_to_num(depth_m, nan=0.0) - 0.4) / 1.2, 0.3, 1.0)[person]
    image[person] = np.array([150.0, 95.0, 60.0]) * shade[:, None]
    return np.asarray(np.clip(image, 0, 255), dtype=np.uint8)


def person_photo(width: int, height: int) -> NDArray[np.uint8]:
    """The photograph, scaled to the canvas height and centred (RGB)."""
    from skimage.data import astronaut

    photo = astronaut()
    scaled = cv2.resize(photo, (height, height), interpolation=cv2.INTER_AREA)
    canvas = np.full((height, width, 3), 90, np.uint8)
    x0 = (width - height) // 2
    canvas[:, x0 : x0 + height] = scaled
    return canvas


def people_photo(people: int, width: int = 1280, height: int = 720) -> NDArray[np.uint8]:
    """``people`` copies of the photograph side by side on one canvas (RGB): several people."""
    from skimage.data import astronaut

    side = min(height, width // people)
    scaled = cv2.resize(astronaut(), (side, side), interpolation=cv2.INTER_AREA)
    canvas = np.full((height, width, 3), 90, np.uint8)
    x0, y0 = (width - side * people) // 2, (height - side) // 2
    for i in range(people):
        canvas[y0 : y0 + side, x0 + i * side : x0 + (i + 1) * side] = scaled
    return canvas


def write_person(path: Path) -> None:
    """A photograph of a person for ``pose`` (the simulator draws no one a pose estimator
    finds): scikit-image's ``astronaut`` on a 1280x720 canvas, as ``bench pose`` times it."""
    rgb = person_photo(1280, 720)
    if not cv2.imwrite(str(path), np.ascontiguousarray(rgb[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, PHOTO_QUALITY]):
        raise OSError(f"{path}: could not write the image")


def write_camera_info(path: Path, cell: CellConfig) -> None:
    path.write_text(yaml.safe_dump(cell.camera.intrinsics.to_camera_info(), sort_keys=False), encoding="utf-8")


def write_voice(folder: Path) -> None:
    """The command WAVs and their index."""
    from app.sim.voices import synthesise
    from modalities.asr.audio import write_wav

    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as scratch:
        for name, text in PHRASES.items():
            audio = synthesise(text, "en-us", WORDS_PER_MINUTE, Path(scratch))
            pad = np.zeros(4000, np.int16)  # 0.25 s of quiet either side, as a microphone hears
            write_wav(folder / name, np.concatenate([pad, audio, pad]))
    index = "file\tsays\n" + "".join(f"{name}\t{text}\n" for name, text in PHRASES.items())
    (folder / "index.tsv").write_text(index, encoding="utf-8")


def write_readme(path: Path) -> None:
    """What the folder holds (this module's description of it)."""
    doc = (__doc__ or "").split("What is made", 1)[-1].split(":", 1)[-1].strip()
    path.write_text("# Sample data\n\nMade by `python -m app samples` (app/sim/samples.py); `python -m app samples "
                    "--check` says whether it is current. \"Try every command on the sample data\" in "
                    f"app/cli/README.md runs each command on it.\n\n{doc}\n", encoding="utf-8")  # fmt: skip


def expected_files() -> set[str]:
    """The paths (in the folder, POSIX) :func:`generate` writes, known before it runs."""
    frames = {f"session/{kind}/{i:06d}.png" for kind in ("color", "depth") for i in range(FRAMES)}
    return {"README.md", "camera_info.yaml", "workplane.yaml", "person.jpg", "session/camera.yaml",
            "session/frames.csv", *frames, "pointing/color.png", "pointing/depth.png", "pointing/keypoints.json",
            "pointing/annotated.png",
            "voice/index.tsv", *(f"voice/{name}" for name in PHRASES)}  # fmt: skip


def generate(folder: Path, cell: CellConfig | None = None, progress: Callable[[str], None] = lambda _: None) -> list[
        Path]:  # fmt: skip
    """Writes every sample file into ``folder`` (which must not hold a session yet) and
    returns them, sorted."""
    cell = cell or CellConfig.load(ROOT / "config" / "cell.yaml")
    rng = np.random.default_rng(SEED)
    folder.mkdir(parents=True, exist_ok=True)
    progress(f"camera_info.yaml, session/ ({FRAMES} frames)")
    write_camera_info(folder / "camera_info.yaml", cell)
    write_session(folder / "session", cell)
    progress("workplane.yaml (calibrate aruco on the first frames)")
    write_workplane(folder, cell)
    progress("pointing/ (two people)")
    write_pointing(folder / "pointing", cell, rng)
    write_pointing_picture(folder, cell)
    progress("person.jpg (a photograph for pose)")
    write_person(folder / "person.jpg")
    progress(f"voice/ ({len(PHRASES)} WAVs, espeak-ng)")
    write_voice(folder / "voice")
    write_readme(folder / "README.md")
    return sorted(p for p in folder.rglob("*") if p.is_file())


def differences(folder: Path = FOLDER, cell: CellConfig | None = None) -> list[str]:
    """What in ``folder`` is not what :func:`generate` makes now: each file missing, extra or
    different, by its path in the folder (empty: the samples are current)."""
    with tempfile.TemporaryDirectory() as scratch:
        fresh = Path(scratch) / "samples"
        made = {p.relative_to(fresh).as_posix() for p in generate(fresh, cell)}
        have = (
            {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()} if folder.is_dir() else set()
        )
        out = [f"{name}: missing" for name in sorted(made - have)]
        out += [f"{name}: not made by the generator" for name in sorted(have - made)]
        out += [f"{name}: differs" for name in sorted(made & have) if not same(fresh / name, folder / name)]
    return out


PIXEL_TOLERANCE = 2  # grey levels, or depth units (mm): another OpenCV's rounding, not another scene
NUMBER_TOLERANCE = 1e-5  # metres, pixels...: the last digits of another library's arithmetic
SAMPLE_TOLERANCE = 8  # of 32767, in a WAV: another build's rounding, not another sound


def same(made: Path, kept: Path) -> bool:
    """Whether ``kept`` is what was ``made``: equal bytes, or, for what a library version may
    round differently, equal content within a tolerance: images pixel by pixel, YAML and JSON
    number by number, WAVs sample by sample."""
    if filecmp.cmp(made, kept, shallow=False):
        return True
    suffix = made.suffix.lower()
    try:
        if suffix in (".png", ".jpg"):
            a, b = (cv2.imread(str(p), cv2.IMREAD_UNCHANGED) for p in (made, kept))
            return a is not None and b is not None and a.shape == b.shape and a.dtype == b.dtype and int(
                np.abs(a.astype(np.int64) - b.astype(np.int64)).max()) <= PIXEL_TOLERANCE  # fmt: skip
        if suffix in (".yaml", ".json"):
            load = json.loads if suffix == ".json" else yaml.safe_load
            return _close(load(made.read_text(encoding="utf-8")), load(kept.read_text(encoding="utf-8")))
        if suffix == ".wav":
            from modalities.asr.audio import read_wav

            a, b = read_wav(made), read_wav(kept)
            return a.shape == b.shape and int(np.abs(a.astype(np.int64) - b).max(initial=0)) <= SAMPLE_TOLERANCE
    except (OSError, ValueError, yaml.YAMLError):
        return False
    return False


def _close(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, int | float) or not isinstance(b, int | float):
        if isinstance(a, dict) and isinstance(b, dict):
            return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
        if isinstance(a, list) and isinstance(b, list):
            return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
        return bool(a == b)
    return abs(a - b) <= NUMBER_TOLERANCE + NUMBER_TOLERANCE * abs(b)
