"""ONNX pose heads through onnxruntime, on graphs that output known tensors."""

import numpy as np
import pytest

from modalities.models import ModelError
from modalities.pose.onnx_pose import OnnxPose, OnnxPoseConfig, peaks_2d

from .onnx_graphs import constant_model

# A 192 x 256 image seen whole by a 192 x 256 top-down model: the crop is the image widened
# by 25 %, so crop pixel p is image pixel 1.25 p - (24, 32).


def to_image(p):
    return 1.25 * np.asarray(p, float) - [24.0, 32.0]


def test_heatmap_head_finds_each_joint_at_its_peak(tmp_path):
    maps = np.full((1, 17, 64, 48), 0.01, np.float32)
    maps[0, 9, 20, 10] = 0.9  # left wrist at cell (10, 20)
    maps[0, 9, 20, 11] = 0.5  # a higher right neighbour: a quarter cell to the right
    maps[0, 0, 5, 30] = 0.7  # nose
    path = constant_model(tmp_path / "hm.onnx", (1, 3, 256, 192), {"heatmaps": maps}, input_name="input")
    (pose,) = OnnxPose(OnnxPoseConfig(path, "heatmap")).estimate(np.zeros((256, 192, 3), np.uint8))
    assert pose.layout.name == "coco17"
    wrist = pose.keypoints[pose.layout.index("left_wrist")]
    np.testing.assert_allclose(wrist, [*to_image([(10.25 + 0.5) * 4 - 0.5, (20 + 0.5) * 4 - 0.5]), 0.9], atol=1e-5)
    assert pose.keypoints[0][2] == pytest.approx(0.7)


def test_simcc_head_reads_both_vectors(tmp_path):
    sx, sy = np.zeros((1, 17, 384), np.float32), np.zeros((1, 17, 512), np.float32)
    sx[0, 10, 100], sy[0, 10, 300] = 0.8, 0.6  # right wrist at input (50, 150)
    path = constant_model(tmp_path / "rtm.onnx", (1, 3, 256, 192), {"simcc_x": sx, "simcc_y": sy}, input_name="input")
    (pose,) = OnnxPose(OnnxPoseConfig(path, "simcc")).estimate(np.zeros((256, 192, 3), np.uint8))
    np.testing.assert_allclose(pose.keypoints[pose.layout.index("right_wrist")], [*to_image([50, 150]), 0.6])


def test_top_down_heads_run_once_per_person_box(tmp_path):
    sx, sy = np.zeros((1, 17, 384), np.float32), np.zeros((1, 17, 512), np.float32)
    sx[0, :, 192], sy[0, :, 256] = 1.0, 1.0  # every joint in the middle of the crop
    path = constant_model(tmp_path / "rtm.onnx", (1, 3, 256, 192), {"simcc_x": sx, "simcc_y": sy}, input_name="input")
    people = [(100.0, 100.0, 196.0, 228.0), (400.0, 50.0, 448.0, 114.0)]
    poses = OnnxPose(OnnxPoseConfig(path, "simcc"), person_boxes=lambda image: people).estimate(
        np.zeros((480, 640, 3), np.uint8)
    )
    centres = [p.keypoints[0][:2] for p in poses]
    np.testing.assert_allclose(centres, [[148, 164], [424, 82]])


def test_yolo_pose_head_finds_several_people_in_the_letterboxed_image(tmp_path):
    k = np.zeros((17, 3))
    k[:, :2], k[:, 2] = [300, 240], 0.9  # input pixels; image (600, 200)
    person = np.concatenate([[320, 240, 100, 200, 0.9], k.reshape(-1)])
    duplicate = person.copy()
    duplicate[4] = 0.8
    other = person.copy()
    other[0], other[4], other[5::3] = 520, 0.7, 500
    faint = person.copy()
    faint[0], faint[4] = 100, 0.2
    out = np.stack([person, duplicate, other, faint], axis=1)[None].astype(np.float32)
    path = constant_model(tmp_path / "yp.onnx", (1, 3, 640, 640), {"output0": out})
    poses = OnnxPose(OnnxPoseConfig(path, "yolo_pose")).estimate(np.zeros((720, 1280, 3), np.uint8))
    assert len(poses) == 2
    np.testing.assert_allclose(poses[0].keypoints[5], [600, 200, 0.9])
    assert poses[1].keypoints[5][0] == pytest.approx(1000)


def test_openpose_head_takes_the_strongest_peak_per_joint(tmp_path):
    maps = np.zeros((1, 57, 46, 46), np.float32)
    maps[0, 4, 23, 23] = 0.8  # right wrist (openpose18 index 4)
    path = constant_model(tmp_path / "op.onnx", (1, 3, 368, 368), {"net_output": maps})
    (pose,) = OnnxPose(OnnxPoseConfig(path, "openpose")).estimate(np.zeros((368, 368, 3), np.uint8))
    assert pose.layout.name == "openpose18"
    np.testing.assert_allclose(pose.keypoints[4], [23.5 * 8 - 0.5, 23.5 * 8 - 0.5, 0.8])


def test_outputs_that_do_not_fit_the_head_are_model_errors(tmp_path):
    path = constant_model(tmp_path / "bad.onnx", (1, 3, 256, 192), {"out": np.zeros((1, 5, 64, 48), np.float32)})
    with pytest.raises(ModelError, match=r"heatmaps must be \(1, 17"):
        OnnxPose(OnnxPoseConfig(path, "heatmap")).estimate(np.zeros((256, 192, 3), np.uint8))
    with pytest.raises(ModelError, match="two outputs"):
        OnnxPose(OnnxPoseConfig(path, "simcc")).estimate(np.zeros((256, 192, 3), np.uint8))
    with pytest.raises(ValueError, match="pose head"):
        OnnxPoseConfig(path, "densepose")


def test_peaks_2d_is_exact_on_flat_neighbours():
    maps = np.zeros((1, 5, 5))
    maps[0, 2, 3] = 1.0
    points, values = peaks_2d(maps)
    np.testing.assert_allclose(points, [[3.0, 2.0]])
    np.testing.assert_allclose(values, [1.0])
