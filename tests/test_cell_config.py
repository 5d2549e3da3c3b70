import re

import pytest

from app.cell import CellConfig
from modalities.schema import ConfigError

from .conftest import CELL_PATH

DEFAULT = CELL_PATH.read_text()


def test_default_cell_loads_as_the_paper_describes_it(cell):
    assert cell.board.size == (0.8, 0.6)
    assert cell.board.marker_ids == (100, 101, 102, 103) and cell.board.marker_size_m == 0.08
    assert {"big_bolt", "small_bolt", "screwdriver", "allen_key", "metallic_box"} <= set(cell.classes)
    assert len(cell.classes) == 12
    assert all(a.size == (0.2, 0.2) for a in cell.areas.values()) and len(cell.areas) == 2
    assert "pick up" in cell.vocabulary.commands["pick"]
    assert cell.vocabulary.no[0] == "no" and cell.vocabulary.yes[0] == "yes"  # not YAML booleans
    assert cell.gesture.buffer_size == 5
    assert cell.phrase("snapped_object", object="big bolt") == "Snapped to object big bolt."
    # the camera sees the whole board and the operator's shoulders
    k = cell.camera.intrinsics
    from app.sim.operator import skeleton

    joints = skeleton(cell.operator)
    pts = [*cell.board.corners_workplane, joints["right_shoulder"], joints["left_shoulder"]]
    for uv in k.project(cell.camera.camera_from_workplane.apply(pts)):
        assert 0 <= uv[0] < k.width and 0 <= uv[1] < k.height


def load_edited(tmp_path, old, new):
    text = DEFAULT.replace(old, new)
    assert text != DEFAULT, f"test edit did not apply: {old!r}"
    path = tmp_path / "cell.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("old", "new", "key", "expected"),
    [
        ("  size: [0.80, 0.60]  ", "  size: [0.80]  ", "board.size", "2 numbers"),
        ("    fx: 920.0\n", "    fx: fast\n", "camera.intrinsics.fx", "finite number"),
        ("  buffer: 5 ", "  bufer: 5 ", "gesture.bufer", "known key"),
        ("  depth_window: 5 ", "  depth_window: 4 ", "gesture.depth_window", "odd"),
        ("  ray: shoulder_wrist", "  ray: hip_wrist", "gesture.ray", "one of shoulder_wrist"),
        (
            "{id: bb2, class: big_bolt,",
            "{id: bb2, class: huge_bolt,",
            "objects[1].class",
            "class id",
        ),
        (
            "{id: bb2, class: big_bolt, at: [0.35, 0.30]}",
            "{id: bb1, class: big_bolt, at: [0.35, 0.30]}",
            "objects[1].id",
            "not used before",
        ),
        ("at: [0.55, 0.30]}", "at: [1.55, 0.30]}", "objects[3].at", "on the 0.8 x 0.6 m board"),
        (
            "{id: pipe, names: [pipe, tube]",
            "{id: Pipe, names: [pipe, tube]",
            "classes[3].id",
            "snake_case",
        ),
        (
            "names: [left area, left side, left]",
            "names: [left area, left side, pick]",
            "areas.left_area.names",
            "vocabulary.commands.pick",
        ),
        (
            '  confirm: "Confirm?"',
            '  confirm: "Confirm {object}?"',
            "feedback.confirm",
            "no placeholders",
        ),
        ('  no_object_seen: "No object seen."\n', "", "feedback.no_object_seen", "present"),
        (
            "    rpy: [0.0, 0.0, -1.5707963267948966]",
            "    quaternion_xyzw: [0, 0, 0, 0]",
            "robot.workplane_in_base",
            "transform",
        ),
        (
            "    translation: [0.20, 0.40, 0.0]",
            "    translation: [0.0, 1.0e+201, 0.0]",
            "robot.workplane_in_base.translation",
            "a number in [-10.0, 10.0]",
        ),  # found by the fuzzer: accepted, then a 600-character error about the detection bounds
        ("  handedness: right", "  handedness: both", "operator.handedness", "one of right, left"),
        ("  samples: 15 ", "  samples: 0 ", "snap.samples", "integer in [1, 1000]"),
        ("  policy: first_valid ", "  policy: fastest ", "snap.policy", "one of first_valid, best_within_window"),
        (
            "    object: [gesture_object, speech_object]",
            "    object: [gesture_area]",
            "snap.servers.object",
            "strategies among",
        ),
        ("  accepted_classes: all", "  accepted_classes: [big_bolt, nut]", "detection.accepted_classes", "class ids"),
        ("  x_range: [0.20, 0.80] ", "  x_range: [0.80, 0.20] ", "detection.x_range", "min < max"),
        (
            '  failed: "Sorry, that failed: {reason}."',
            '  failed: "Sorry: {reason:d}."',
            "feedback.failed",
            "placeholders take words",
        ),  # it would raise the first time it is said
        (
            "center: [0.68, 0.45], size: [0.20, 0.20]}",
            "center: [0.75, 0.45], size: [0.20, 0.20]}",
            "areas[1].center",
            "an area lying on the 0.8 x 0.6 m board",
        ),  # its centre is on the board, not all of it
        ("  zone_radius: 0.5 ", "  zone_radius: 0 ", "operator.zone_radius", "a number in (0.0"),
        (
            "dictionary: DICT_ARUCO_ORIGINAL",
            "dictionary: DICT_BOGUS",
            "board.markers.dictionary",
            "an OpenCV ArUco dictionary",
        ),
        (
            "dictionary: DICT_ARUCO_ORIGINAL",
            "dictionary: DICT_4X4_50",
            "board.markers.ids",
            "marker ids of DICT_4X4_50 (0 to 49)",
        ),  # ids 100-103 do not exist in it
        ("    size: 0.08\n", "    size: 1e6\n", "board.markers.size", "a number in (0.0, 0.3]"),
        ("    fx: 920.0\n", "    fx: 1e-300\n", "camera.intrinsics", "focal lengths must be 1 to"),
        (
            "    width: 1280\n    height: 720\n",
            "    width: 100000\n    height: 100000\n",
            "camera.intrinsics",
            "16 to 16384 pixels",
        ),  # it would allocate 74 GiB of depth image
        ("    ppx: 639.5\n", "    ppx: 2000.0\n", "camera.intrinsics", "principal point must lie in the"),
        (
            "    look_at: [0.40, 0.68, 0.10]",
            "    look_at: [0.40, -3.0, 1.0]",
            "camera.pose",
            "sees the whole board (its lower-left corner is behind the camera",
        ),  # looking away from it
        ("  x_range: [0.20, 0.80]", "  x_range: [2.0, 3.0]", "detection.x_range", "bounds that overlap the board"),
        ("  policy: nearest ", "  policy: closest ", "operator.policy", "one of nearest"),
        ("  engine: whisper ", "  engine: vosk ", "speech.engine", "one of whisper, sphinx"),
        ("  min_confidence: 0.6 ", "  min_confidence: 6 ", "speech.min_confidence", "a number in [0.0, 1.0]"),
        (
            "  engine: whisper ",
            "  engine: whisper\n  model: no/such/folder\n",
            "speech.model",
            "a folder with a CTranslate2 Whisper model",
        ),
        ("  confirm: when_unsure ", "  confirm: sometimes ", "dialogue.confirm", "one of always, when_unsure, never"),
    ],
)
def test_invalid_cells_name_the_file_the_key_and_what_was_expected(tmp_path, old, new, key, expected):
    path = load_edited(tmp_path, old, new)
    with pytest.raises(ConfigError) as err:
        CellConfig.load(path)
    message = str(err.value)
    assert str(path) in message
    assert err.value.key == key, message
    assert re.search(re.escape(expected), message), message


def test_not_yaml_is_a_clear_error(tmp_path):
    path = tmp_path / "cell.yaml"
    path.write_text("board: [unclosed\n")
    with pytest.raises(ConfigError, match="valid YAML") as err:
        CellConfig.load(path)
    assert str(err.value).startswith(f"{path}:2:1:")  # the file, line and column


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"name: a\nname: b\n", r":2:1: expected valid YAML \(while reading a mapping; found the key 'name' twice\)"),
        (b"name: caf\xe9\n", r": expected UTF-8 text \(byte 9 is not UTF-8\)"),
    ],
)
def test_files_that_yaml_would_read_wrongly_are_refused(tmp_path, content, expected):
    path = tmp_path / "cell.yaml"
    path.write_bytes(content)
    with pytest.raises(ConfigError, match=expected):
        CellConfig.load(path)


def test_yaml_1_2_numbers_and_a_byte_order_mark_are_read(tmp_path):
    cell = CELL_PATH.read_text().replace("  radius: 0.05 ", "  radius: 5e-2 ")
    path = tmp_path / "cell.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + cell.encode())
    assert CellConfig.load(path).snap.radius_m == 0.05


def _perception(tmp_path, text):
    """The default cell with its perception section replaced by ``text``."""
    import textwrap

    cell = CELL_PATH.read_text()
    cell = cell[: cell.index("\nperception:")]
    path = tmp_path / "cell.yaml"
    path.write_text(cell + "\nperception:\n" + textwrap.indent(text.strip(), "  ") + "\n")
    return path


def test_perception_section_chooses_models_relative_to_the_cell_file(tmp_path):
    from modalities.detectors.yolo import YoloConfig
    from modalities.pose.onnx_pose import OnnxPoseConfig

    path = _perception(
        tmp_path,
        """
pose: {estimator: onnx, model: models/rtm.onnx, head: simcc, input_size: [192, 256]}
objects: {detector: yolo, model: models/bolts.onnx, layout: yolov8, classes: {bolt_big: big_bolt}}
detect_every: 3
""",
    )
    p = CellConfig.load(path).perception
    assert isinstance(p.pose, OnnxPoseConfig) and p.pose.model == tmp_path / "models" / "rtm.onnx"
    assert p.pose.input_size == (192, 256) and p.detect_every == 3
    assert isinstance(p.objects, YoloConfig) and p.objects.classes == {"bolt_big": "big_bolt"}


@pytest.mark.parametrize(
    "text, key",
    [("objects: {detector: aruco, markers: {1: spanner}}", "perception.objects.markers.1"),
     ("objects: {detector: yolo, model: m.onnx, layout: yolov7, classes: {}}", "perception.objects.layout"),
     ("pose: {estimator: onnx, model: m.onnx, head: densepose}", "perception.pose.head"),
     ("pose: {estimator: openpose}", "perception.pose.estimator"),
     ("detect_every: 0", "perception.detect_every"),
     ("objects: {detector: aruco, dictionary: DICT_BOGUS, markers: {1: pipe}}", "perception.objects.dictionary"),
     ("objects: {detector: aruco, markers: {1: [1, 2]}}", "perception.objects.markers.1"),
     ("objects: {detector: aruco, markers: {77: pipe}}", "perception.objects.markers.77")],
)  # fmt: skip
def test_perception_errors_name_the_key(tmp_path, text, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        CellConfig.load(_perception(tmp_path, text))


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("center: [0.12, 0.45], size: [0.20, 0.20]}", "center: [0.12, 0.45], size: [1.0e-9, 0.20]}", "areas[0].size"),
        ("center: [0.68, 0.45], size: [0.20, 0.20]}", "center: [0.20, 0.45], size: [0.20, 0.20]}", "areas[1]"),
        ("  timeout: 20.0 ", "  timeout: 1.0e300 ", "snap.timeout"),
        ("  radius: 0.05 ", "  radius: 1000 ", "snap.radius"),
        ("  stale_after: 0.5 ", "  stale_after: 1.0e300 ", "gesture.stale_after"),
        ("  min_ray_length: 0.08 ", "  min_ray_length: 1000 ", "gesture.min_ray_length"),
        ("  position: [0.40, 0.85]", "  position: [50, 50]", "operator.position"),
        ("  depth_scale: 0.001 ", "  depth_scale: 1.0 ", "camera.depth_scale"),
        ("  fillers: [please, the,", "  fillers: [please, stop, the,", "vocabulary.fillers"),
    ],
)  # fmt: skip
def test_a_value_no_real_cell_could_have_is_refused(tmp_path, old, new, key):
    with pytest.raises(ConfigError) as err:
        CellConfig.load(load_edited(tmp_path, old, new))
    assert err.value.key == key, str(err.value)


@pytest.mark.parametrize(
    ("old", "new", "needle", "value"),
    [
        ("    fx: 920.0\n", "    fx: fast\n", "fx: fast", "fast"),  # a bad value: its line and column
        ("  buffer: 5 ", "  buffer: -5 ", "buffer: -5", "-5"),
        ("  tick_hz: 10.0 ", "  tick_hz: 10.0\n  tick_rate: 5 ", "tick_rate: 5", "5"),  # an unknown key
        (
            "  - {id: bb2, class: big_bolt",
            "  - {id: bb1, class: big_bolt",
            "{id: bb1, class: big_bolt, at: [0.35",
            "bb1",
        ),  # an id used twice: the second
    ],
)
def test_a_bad_value_is_reported_at_its_line_and_column(tmp_path, old, new, needle, value):
    path = load_edited(tmp_path, old, new)
    text = path.read_text()
    offset = text.index(needle) + needle.index(value)
    line = text.count("\n", 0, offset) + 1
    column = offset - text.rfind("\n", 0, offset)
    with pytest.raises(ConfigError) as err:
        CellConfig.load(path)
    assert err.value.at == (line, column), str(err.value)
    assert str(err.value).startswith(f"{path}:{line}:{column}: key "), str(err.value)


def test_a_text_parsed_again_gives_a_document_of_its_own_with_the_same_marks():
    """parse_yaml keeps what it parsed (the same cell file for every session of a process):
    each caller still gets its own copy, and a change to one is not in the next."""
    from modalities.schema import parse_yaml

    text = CELL_PATH.read_text()
    first = parse_yaml(text)
    first["name"], first["classes"][0]["id"] = "changed", "changed"
    first["classes"].append({"id": "extra"})
    second = parse_yaml(text)
    assert second["name"] != "changed" and second["classes"][0]["id"] != "changed"
    assert len(second["classes"]) == len(first["classes"]) - 1
    assert second.marks == first.marks and second["classes"][0].mark == first["classes"][0].mark
    assert second == parse_yaml(text + "\n")  # the same document from another text
