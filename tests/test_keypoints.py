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
    poses = [Pose2D(layout("body25"), np.arange(75, dtype=float).reshape(25, 3), person_id=3)]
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
