"""Every loader a user feeds, fuzzed with hypothesis: generated valid files are accepted and
round-trip; mutated ones (other types, missing and unknown keys, NaN and infinities, huge and
tiny numbers, empty lists, random bytes, other encodings) are either accepted or refused with
one line that names the file, never a traceback; numbers that are not finite are always
refused."""

from __future__ import annotations

import copy
import json
import math
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.cell import CellConfig
from app.errors import USER_ERRORS
from app.runtime.images import read_depth, write_depth
from app.sim.scenario import load_scenario
from modalities.asr.audio import read_wav, write_wav
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.keypoints import Pose2D, layout, openpose_json, read_openpose_json
from modalities.schema import parse_yaml
from modalities.workplane import Workplane

from .conftest import CELL_PATH, ROOT

FUZZ = settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
SCENARIO = ROOT / "tests" / "scenarios" / "give_by_speech.yaml"
NOT_FINITE = (math.nan, math.inf, -math.inf)

odd_values = st.one_of(
    st.sampled_from([*NOT_FINITE, 0, -1, 1e300, -1e300, 1e-300, 1e6, "", "banana", [], {}, None, True, [1, 2]]),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=20),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=5),
)


def outcome(load: Callable[[Path], Any], path: Path) -> str:
    """ "ok", or "refused" with one line naming the file; anything else fails the test."""
    try:
        load(path)
    except USER_ERRORS as exc:
        message = str(exc)
        assert "\n" not in message.strip(), message
        assert str(path) in message, message
        assert len(message) < 600, message  # not 54 numbers
        return "refused"
    return "ok"


def leaves(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path to a value in a YAML document (dict keys and list indices)."""
    out = [prefix] if prefix else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += leaves(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += leaves(v, (*prefix, i))
    return out


def replaced(doc: Any, where: tuple[Any, ...], value: Any) -> Any:
    doc = copy.deepcopy(doc)
    node = doc
    for k in where[:-1]:
        node = node[k]
    if value is _DELETE:
        del node[where[-1]]
    else:
        node[where[-1]] = value
    return doc


_DELETE = object()


def is_number_node(doc: Any, where: tuple[Any, ...]) -> bool:
    node = doc
    for k in where:
        node = node[k]
    return isinstance(node, int | float) and not isinstance(node, bool)


def write_yaml(folder: Path, doc: Any, name: str = "f.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(doc, allow_unicode=True, sort_keys=False), encoding="utf-8")
    return path


def mutation_test(base: dict[str, Any], load: Callable[[Path], Any], data: st.DataObject, name: str) -> None:
    paths = leaves(base)
    where = data.draw(st.sampled_from(paths), label="key")
    value = data.draw(st.one_of(odd_values, st.just(_DELETE)), label="value")
    doc = replaced(base, where, value)
    with tempfile.TemporaryDirectory() as folder:
        path = write_yaml(Path(folder), doc, name)
        result = outcome(load, path)
    if is_number_node(base, where) and isinstance(value, float) and not math.isfinite(value):
        assert result == "refused", f"{where} = {value} accepted"


# -- the cell file -------------------------------------------------------------------------------
CELL_DOC = parse_yaml(CELL_PATH.read_text())  # YAML 1.2 booleans: "yes" is a word
# the sections a cell file may leave out (config/README.md); without any other the default cell
# is refused (``groups`` too: its classes name groups)
DEFAULTED_SECTIONS = {"gesture", "snap", "detection", "dialogue", "objects", "perception", "speech"}


@pytest.mark.slow
@FUZZ
@given(st.data())
def test_a_mutated_cell_file_is_accepted_or_refused_in_one_line(data):
    mutation_test(CELL_DOC, CellConfig.load, data, "cell.yaml")


@pytest.mark.slow
@FUZZ
@given(key=st.sampled_from([k for k in CELL_DOC if k != "name"]), extra=st.text(min_size=1, max_size=10))
def test_a_cell_file_with_an_unknown_or_missing_key_is_refused(key, extra):
    with tempfile.TemporaryDirectory() as folder:
        unknown = write_yaml(Path(folder), {**CELL_DOC, f"x_{extra}": 1})
        assert outcome(CellConfig.load, unknown) == "refused"
        missing = write_yaml(Path(folder), {k: v for k, v in CELL_DOC.items() if k != key}, "m.yaml")
        expected = "ok" if key in DEFAULTED_SECTIONS else "refused"
        assert outcome(CellConfig.load, missing) == expected, key


def test_the_cell_file_round_trips(tmp_path):
    again = CellConfig.load(write_yaml(tmp_path, CELL_DOC))
    first = CellConfig.load(CELL_PATH)
    assert (again.classes, again.areas, again.board, again.objects) == (
        first.classes, first.areas, first.board, first.objects)  # fmt: skip


# -- the scenario file ---------------------------------------------------------------------------
SCENARIO_DOC = parse_yaml(SCENARIO.read_text())
SCENARIO_DOC["cell"] = str(CELL_PATH)


@FUZZ
@given(st.data())
def test_a_mutated_scenario_is_accepted_or_refused_in_one_line(data):
    mutation_test(SCENARIO_DOC, load_scenario, data, "scenario.yaml")


@FUZZ
@given(x=st.floats(-1e300, 1e300), y=st.floats(-1e300, 1e300))
def test_a_scenario_object_anywhere_is_on_the_board_or_refused(x, y):
    doc = copy.deepcopy(SCENARIO_DOC)
    doc["world"] = {"objects": [{"id": "o1", "class": "pipe", "at": [x, y]}]}
    doc["expect"] = [{"said": "pipe"}]
    with tempfile.TemporaryDirectory() as folder:
        result = outcome(load_scenario, write_yaml(Path(folder), doc))
    assert result == ("ok" if 0 <= x <= 0.8 and 0 <= y <= 0.6 else "refused")


# -- the workplane file --------------------------------------------------------------------------
rectangles = st.tuples(
    st.floats(0.2, 1.5), st.floats(0.2, 1.5),  # size
    st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(0.8, 3.0),  # its centre's direction and distance
    st.floats(-0.4, 0.4), st.floats(-0.4, 0.4), st.floats(-math.pi, math.pi),  # tilt and turn
)  # fmt: skip


def corners(size_x: float, size_y: float, dx: float, dy: float, z: float, rx: float, ry: float, rz: float) -> Any:
    """A board centred at ``(dx * z, dy * z, z)``, tilted at most 0.57 rad off facing the camera: the
    camera sees its face (the centre is at most 23 degrees off the optical axis) and every corner
    stays at z > 0.23 m (half the diagonal is at most 1.07 m)."""
    from modalities.geometry.transform import RigidTransform

    pose = RigidTransform.from_rpy([dx * z, dy * z, z], [math.pi + rx, ry, rz])  # facing the camera
    local = np.array([[0, 0, 0], [0, size_y, 0], [size_x, size_y, 0], [size_x, 0, 0]], dtype=float)
    return pose.apply(local - [size_x / 2, size_y / 2, 0])


@FUZZ
@given(rectangles)
def test_a_saved_workplane_loads_back_the_same(r):
    wp = Workplane.from_corners(corners(*r))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "w.yaml"
        wp.save(path)
        again = Workplane.load(path)
    assert np.allclose(again.corners_camera, wp.corners_camera, atol=1e-6)
    assert np.allclose(again.camera_from_workplane.as_matrix(), wp.camera_from_workplane.as_matrix(), atol=1e-5)


@FUZZ
@given(st.data())
def test_a_mutated_workplane_is_accepted_or_refused_in_one_line(data):
    wp = Workplane.from_corners(corners(0.8, 0.6, 0.0, 0.0, 1.5, 0.3, 0.0, 0.0))
    base = yaml.safe_load(yaml.safe_dump({"workplane": wp.to_dict()}))
    mutation_test(base, Workplane.load, data, "workplane.yaml")


# -- intrinsics ------------------------------------------------------------------------------------
intrinsics = st.builds(
    lambda w, h, f, a, cx, cy: {"width": w, "height": h, "fx": f, "fy": f * a, "ppx": cx * (w - 1),
                                "ppy": cy * (h - 1), "model": "brown_conrady", "coeffs": [0.0] * 5},
    st.integers(64, 4096), st.integers(64, 4096), st.floats(50, 5000), st.floats(0.8, 1.25),
    st.floats(0.2, 0.8), st.floats(0.2, 0.8),
)  # fmt: skip


@FUZZ
@given(intrinsics)
def test_valid_intrinsics_load_as_written(doc):
    with tempfile.TemporaryDirectory() as folder:
        k = CameraIntrinsics.from_file(write_yaml(Path(folder), doc))
    assert (k.width, k.height, k.fx, k.fy, k.ppx, k.ppy) == tuple(doc[n] for n in ("width", "height", "fx", "fy",
                                                                                  "ppx", "ppy"))  # fmt: skip


@FUZZ
@given(st.data())
def test_mutated_intrinsics_are_accepted_or_refused_in_one_line(data):
    flat = {"width": 1280, "height": 720, "fx": 920.0, "fy": 920.0, "ppx": 639.5, "ppy": 359.5,
            "model": "inverse_brown_conrady", "coeffs": [0.0] * 5}  # fmt: skip
    camera_info = {"image_width": 640, "image_height": 480, "camera_name": "cam", "distortion_model": "plumb_bob",
                   "camera_matrix": {"rows": 3, "cols": 3, "data": [600.0, 0, 319.5, 0, 600.0, 239.5, 0, 0, 1]},
                   "distortion_coefficients": {"rows": 1, "cols": 5, "data": [0.0] * 5}}  # fmt: skip
    base = data.draw(st.sampled_from([flat, camera_info]), label="layout")
    mutation_test(base, CameraIntrinsics.from_file, data, "intrinsics.yaml")


@FUZZ
@given(w=st.integers(1, 10**6), h=st.integers(1, 10**6), f=st.floats(1e-300, 1e300))
def test_intrinsics_of_any_size_never_allocate_or_crash(w, h, f):
    doc = {"width": w, "height": h, "fx": f, "fy": f, "ppx": w / 2, "ppy": h / 2, "model": "none", "coeffs": [0.0] * 5}
    with tempfile.TemporaryDirectory() as folder:
        result = outcome(CameraIntrinsics.from_file, write_yaml(Path(folder), doc))
    if not (16 <= w <= 16384 and 16 <= h <= 16384 and 1.0 <= f <= 1e6):
        assert result == "refused", doc


# -- keypoints JSON ---------------------------------------------------------------------------------
keypoint_rows = st.lists(st.tuples(st.floats(0, 1279), st.floats(0, 719), st.floats(0, 1)), min_size=18, max_size=18)


@FUZZ
@given(st.lists(keypoint_rows, min_size=0, max_size=3))
def test_openpose_json_round_trips(people):
    poses = [Pose2D(layout("openpose18"), np.array(p, dtype=np.float64), i) for i, p in enumerate(people)]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "k.json"
        path.write_text(json.dumps(openpose_json(poses)))
        again = read_openpose_json(path, "openpose18")
    assert len(again) == len(poses)
    for a, b in zip(again, poses, strict=True):
        assert np.allclose(a.keypoints, b.keypoints, atol=1e-3) and a.person_id == b.person_id  # 3 decimals


@FUZZ
@given(st.data())
def test_mutated_keypoints_are_accepted_or_refused_in_one_line(data):
    pose = Pose2D(layout("openpose18"), np.tile([[100.0, 200.0, 0.9]], (18, 1)), 0)
    base = json.loads(json.dumps(openpose_json([pose])))
    where = data.draw(st.sampled_from(leaves(base)), label="key")
    value = data.draw(st.one_of(odd_values, st.just(_DELETE)), label="value")
    doc = replaced(base, where, value)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "k.json"
        path.write_text(json.dumps(doc))  # NaN and Infinity as JavaScript writes them
        result = outcome(lambda p: read_openpose_json(p, "openpose18"), path)
    keypoint = len(where) == 4 and where[2] == "pose_keypoints_2d"
    if keypoint and isinstance(value, float) and not math.isfinite(value):
        assert result == "refused", (where, value)
    confidence = keypoint and where[3] % 3 == 2 and isinstance(value, int | float) and not isinstance(value, bool)
    if confidence and not 0 <= value <= 1:
        assert result == "refused", (where, value)  # a confidence outside [0, 1]


# -- WAV and depth PNG -----------------------------------------------------------------------------
@FUZZ
@given(st.lists(st.integers(-32768, 32767), min_size=1, max_size=4000))
def test_a_16_khz_wav_round_trips(samples):
    audio = np.array(samples, dtype=np.int16)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "a.wav"
        write_wav(path, audio)
        assert np.array_equal(read_wav(path), audio)


@FUZZ
@given(st.integers(0, 5000))
def test_a_truncated_wav_is_refused_or_read(cut):
    audio = (np.sin(np.arange(8000) / 10) * 8000).astype(np.int16)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "a.wav"
        write_wav(path, audio)
        path.write_bytes(path.read_bytes()[:cut])
        outcome(read_wav, path)


@FUZZ
@given(st.integers(1, 64), st.integers(1, 64), st.integers(0, 2**32 - 1))
def test_a_depth_png_round_trips(w, h, seed):
    data = np.random.default_rng(seed).integers(0, 65535, size=(h, w), dtype=np.uint16)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "d.png"
        write_depth(path, DepthImage(data, 0.001))
        assert np.array_equal(read_depth(path).data, data)


# -- any file, random bytes or another encoding ---------------------------------------------------
LOADERS: dict[str, Callable[[Path], Any]] = {
    "cell": CellConfig.load,
    "scenario": load_scenario,
    "workplane": Workplane.load,
    "intrinsics": CameraIntrinsics.from_file,
    "keypoints": lambda p: read_openpose_json(p, "openpose18"),
    "wav": read_wav,
    "depth": read_depth,
}


@FUZZ
@given(loader=st.sampled_from(sorted(LOADERS)), content=st.binary(max_size=300))
def test_random_bytes_are_refused_in_one_line(loader, content):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "input"
        path.write_bytes(content)
        result = outcome(LOADERS[loader], path)
    assert result == "refused", content


@pytest.mark.parametrize("loader", ["cell", "scenario", "workplane", "intrinsics", "keypoints"])
@pytest.mark.parametrize("encoding", ["utf-16", "latin-1"])
def test_a_file_in_another_encoding_is_refused_naming_the_file(tmp_path, loader, encoding):
    source = {"cell": CELL_PATH, "scenario": SCENARIO, "keypoints": None}.get(loader)
    if loader == "workplane":
        text = "workplane:\n  source: café\n  corners_camera: []\n"
    elif loader == "intrinsics":
        text = "width: 640 # café\nheight: 480\n"
    elif loader == "keypoints":
        text = '{"people": [], "version": "café"}'
    else:
        assert source is not None
        text = source.read_text() + "\n# café\n"
    path = tmp_path / f"input.{encoding}"
    path.write_bytes(text.encode(encoding))
    assert outcome(LOADERS[loader], path) == "refused"
