import json

import numpy as np
import pytest

from modalities.keypoints import LAYOUTS, Pose2D, layout, openpose_json, read_openpose_json
from modalities.schema import ConfigError


def test_layouts_have_their_sizes_and_both_arms():
    assert {name: lay.size for name, lay in LAYOUTS.items()} == {
        "openpose18": 18,
        "body25": 25,
        "coco17": 17,
        "blazepose33": 33,
    }
    for lay in LAYOUTS.values():
        assert len(set(lay.names)) == lay.size
        for joint in ("shoulder", "elbow", "wrist"):
            assert lay.index(f"right_{joint}") is not None and lay.index(f"left_{joint}") is not None
    # OpenDR's order, as the reference reads it
    op = layout("openpose18")
    assert [op.index(j) for j in ("right_shoulder", "right_wrist", "left_shoulder", "left_wrist")] == [2, 4, 5, 7]
    assert layout("coco17").index("neck") is None


def test_openpose_json_round_trip(tmp_path):
    rows = np.arange(75, dtype=float).reshape(25, 3)
    rows[:, 2] = np.round(np.linspace(0, 1, 25), 3)  # confidences (written with 3 decimals)
    poses = [Pose2D(layout("body25"), rows, person_id=3)]
    path = tmp_path / "k.json"
    path.write_text(json.dumps(openpose_json(poses)))
    back = read_openpose_json(path, "body25")
    assert back[0].person_id == 3
    assert np.allclose(back[0].keypoints, poses[0].keypoints)


def test_wrong_keypoint_count_names_the_person(tmp_path):
    path = tmp_path / "k.json"
    path.write_text(json.dumps({"people": [{"pose_keypoints_2d": [1.0] * 54}, {"pose_keypoints_2d": [1.0] * 75}]}))
    with pytest.raises(ConfigError) as err:
        read_openpose_json(path, "openpose18")
    assert err.value.key == "people[1].pose_keypoints_2d" and "54 numbers for layout openpose18" in str(err.value)
    with pytest.raises(ConfigError, match="unknown keypoint layout"):
        read_openpose_json(path, "openpose19")


@pytest.mark.parametrize(
    ("person", "key"),
    [
        ({"pose_keypoints_2d": [1.0, 2.0, 5.0] * 18}, "people[0].pose_keypoints_2d[0:3]"),  # confidence 5
        ({"pose_keypoints_2d": [1.0, 2.0, 0.5] * 17 + [float("nan"), 2.0, 0.5]}, "people[0].pose_keypoints_2d[51:54]"),
    ],
)
def test_keypoints_that_are_not_finite_or_confidences_outside_0_1_are_refused(tmp_path, person, key):
    path = tmp_path / "k.json"
    path.write_text(json.dumps({"people": [person]}))
    with pytest.raises(ConfigError) as err:
        read_openpose_json(path, "openpose18")
    assert err.value.key == key and str(path) in str(err.value)
    assert len(str(err.value)) < 200  # the keypoint's three numbers, not 54


def test_minus_one_or_no_person_id_is_not_tracked(tmp_path):
    path = tmp_path / "k.json"
    flat = [1.0, 2.0, 0.5] * 18
    people = [{"person_id": [-1], "pose_keypoints_2d": flat}, {"pose_keypoints_2d": flat},
              {"person_id": 7.0, "pose_keypoints_2d": flat}]  # fmt: skip
    path.write_text(json.dumps({"people": people}))
    assert [p.person_id for p in read_openpose_json(path, "openpose18")] == [None, None, 7]


@pytest.mark.parametrize("pid", [[float("inf")], float("nan"), 1e300, "3", [1, 2], -2, 2.5, True])
def test_a_person_id_that_is_no_track_id_is_refused(tmp_path, pid):
    path = tmp_path / "k.json"
    path.write_text(json.dumps({"people": [{"person_id": pid, "pose_keypoints_2d": [1.0, 2.0, 0.5] * 18}]}))
    with pytest.raises(ConfigError) as err:
        read_openpose_json(path, "openpose18")
    assert err.value.key == "people[0].person_id"


def test_a_keypoint_a_billion_pixels_out_is_refused(tmp_path):
    path = tmp_path / "k.json"
    flat = [1.0, 2.0, 0.5] * 18
    flat[4 * 3] = 1e9  # the right wrist of openpose18
    path.write_text(json.dumps({"people": [{"pose_keypoints_2d": flat}]}))
    with pytest.raises(ConfigError) as err:
        read_openpose_json(path, "openpose18")
    assert err.value.key == "people[0].pose_keypoints_2d[12:15]"
