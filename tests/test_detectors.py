"""Object detection: YOLO ONNX decoding through onnxruntime, ArUco-tagged objects, and the
localisation of detections in the base frame."""

import cv2
import numpy as np
import pytest

from app.sim.camera import SimulatedCamera
from modalities.detectors import ImageDetection
from modalities.detectors.aruco_objects import ArucoObjectDetector
from modalities.detectors.letterbox import letterbox
from modalities.detectors.localisation import ObjectLocaliser
from modalities.detectors.yolo import YoloConfig, YoloDetector, decode
from modalities.geometry.boxes import nms
from modalities.models import ModelError
from modalities.workplane import Workplane

from .onnx_graphs import constant_model

NAMES = "{0: 'bolt_big', 1: 'bolt_small', 2: 'cup'}"
CLASSES = {"bolt_big": "big_bolt", "bolt_small": "small_bolt"}  # no cup in this cell


def v5_rows() -> np.ndarray:
    # input pixels of a 640 x 640 letterbox of a 1280 x 720 image: scale 0.5, 140 px bars
    return np.array([
        [320, 240, 40, 20, 0.9, 0.9, 0.1, 0.0],   # big bolt at image (640, 200), 80 x 40
        [322, 241, 40, 20, 0.8, 0.9, 0.1, 0.0],   # the same bolt again: suppressed
        [324, 240, 40, 20, 0.9, 0.1, 0.8, 0.0],   # a small bolt overlapping it: kept (class-wise)
        [100, 400, 30, 30, 0.9, 0.0, 0.0, 0.95],  # a cup: not a class of the cell
        [500, 300, 30, 30, 0.3, 0.9, 0.0, 0.0],   # below the threshold (0.27)
    ], dtype=np.float32)  # fmt: skip


@pytest.fixture(params=["yolov5", "yolov8"])
def yolo(request, tmp_path):
    rows = v5_rows()
    if request.param == "yolov8":  # (1, 4 + C, N), no objectness: fold it into the classes
        rows = np.concatenate([rows[:, :4], rows[:, 5:] * rows[:, 4:5]], axis=1).T
    path = constant_model(tmp_path / "yolo.onnx", (1, 3, 640, 640), {"output0": rows[None]}, {"names": NAMES})
    return YoloDetector(YoloConfig(path, request.param, CLASSES))


def test_yolo_decodes_boxes_back_to_the_image_with_classwise_nms(yolo):
    found = yolo.detect(np.zeros((720, 1280, 3), np.uint8))
    assert sorted(d.class_id for d in found) == ["big_bolt", "small_bolt"]
    big = next(d for d in found if d.class_id == "big_bolt")
    assert big.center_px == pytest.approx((640, 200))
    assert big.box_px == pytest.approx((600, 180, 680, 220))
    assert big.score == pytest.approx(0.81)


def test_yolo_configuration_errors_name_the_problem(tmp_path):
    path = constant_model(tmp_path / "y.onnx", (1, 3, 640, 640), {"output0": v5_rows()[None]})
    with pytest.raises(ModelError, match="no class labels"):
        YoloDetector(YoloConfig(path, "yolov5", CLASSES))
    with pytest.raises(ValueError, match="not the model's"):
        YoloDetector(YoloConfig(path, "yolov5", {"bolt": "big_bolt"}, names=("bolt_big", "bolt_small", "cup")))
    with pytest.raises(ModelError, match="no such file"):
        YoloDetector(YoloConfig(tmp_path / "missing.onnx", "yolov5", CLASSES))
    (tmp_path / "junk.onnx").write_bytes(b"junk")
    with pytest.raises(ModelError, match="cannot load"):
        YoloDetector(YoloConfig(tmp_path / "junk.onnx", "yolov5", CLASSES))
    with pytest.raises(ValueError, match="layout"):
        YoloConfig(path, "yolov7", CLASSES)
    with pytest.raises(ValueError, match=r"YOLOv8 output must be"):
        decode(v5_rows()[None], "yolov8", 3)


def test_letterbox_keeps_the_aspect_ratio_and_maps_back():
    canvas, box = letterbox(np.full((720, 1280, 3), 255, np.uint8), (640, 640))
    assert canvas.shape == (640, 640, 3) and box.scale == 0.5 and box.pad_y == 140
    assert (canvas[:140] == 114).all() and (canvas[140:500] == 255).all()
    assert box.to_image(np.array([320.0, 140.0])) == pytest.approx([640, 0])


def test_nms_is_greedy_and_classwise_on_request():
    boxes = np.array([[0, 0, 10, 10], [1, 0, 11, 10], [0, 0, 10, 10]], dtype=float)
    scores = np.array([0.9, 0.8, 0.7])
    assert nms(boxes, scores, 0.5).tolist() == [0]
    assert nms(boxes, scores, 0.5, np.array([0, 0, 1])).tolist() == [0, 2]
    with pytest.raises(ValueError, match="iou_threshold"):
        nms(boxes, scores, 1.5)


def test_aruco_tagged_objects_are_found_with_their_class_and_marker():
    image = np.full((480, 640, 3), 255, np.uint8)
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    for marker_id, (x, y) in ((3, (100, 100)), (7, (400, 250)), (9, (250, 350))):
        image[y : y + 60, x : x + 60] = cv2.aruco.generateImageMarker(dictionary, marker_id, 60)[:, :, None]
    found = ArucoObjectDetector({3: "big_bolt", 7: "screwdriver"}).detect(image)
    assert [(d.class_id, d.key) for d in found] == [("big_bolt", 3), ("screwdriver", 7)]  # 9: not an object
    assert found[1].center_px == pytest.approx((429.5, 279.5), abs=1.0)


@pytest.fixture()
def localiser(cell):
    m = cell.camera
    workplane = Workplane.from_corners(m.camera_from_workplane.apply(cell.board.corners_workplane))
    camera = SimulatedCamera(m.intrinsics, m.camera_from_workplane, m.depth_scale_m)
    return ObjectLocaliser(m.intrinsics, workplane.camera_from_workplane.inverse()), camera


def _seen(cell, camera, class_id, xy, key=None):
    u, v = cell.camera.intrinsics.project(cell.camera.camera_from_workplane.apply([xy[0], xy[1], 0.0]))
    return ImageDetection(class_id, 0.9, (u - 10, v - 8, u + 10, v + 8), (float(u), float(v)), key)


def test_localisation_puts_detections_where_they_lie_on_the_board(cell, localiser):
    loc, camera = localiser
    depth = camera.table_image()
    found = loc.locate([_seen(cell, camera, "big_bolt", (0.3, 0.2))], depth, 0.0)
    assert len(found) == 1 and np.linalg.norm(np.array(found[0].p_workplane) - [0.3, 0.2, 0.0]) < 0.005
    assert found[0].instance_id == "big_bolt_1" and found[0].stamp == 0.0


def test_an_object_called_another_class_keeps_its_id_and_one_lying_on_another_keeps_two(cell, localiser):
    loc, camera = localiser
    depth = camera.table_image()
    (hole,) = loc.locate([_seen(cell, camera, "bolt_hole", (0.3, 0.2))], depth, 0.0)
    (flicker,) = loc.locate([_seen(cell, camera, "big_bolt", (0.3, 0.2))], depth, 0.1)  # one frame's mistake
    assert flicker.instance_id == hole.instance_id == "bolt_hole_1"  # so the filter's class votes see it
    both = loc.locate([_seen(cell, camera, "bolt_hole", (0.3, 0.2)), _seen(cell, camera, "big_bolt", (0.3, 0.2))],
                      depth, 0.2)  # fmt: skip
    assert {d.class_id: d.instance_id for d in both} == {"bolt_hole": "bolt_hole_1", "big_bolt": "big_bolt_1"}


def test_localisation_keeps_identities_and_drops_what_has_no_depth(cell, localiser):
    loc, camera = localiser
    depth = camera.table_image()
    first = loc.locate([_seen(cell, camera, "big_bolt", (0.3, 0.2)), _seen(cell, camera, "big_bolt", (0.5, 0.2))],
                       depth, 0.0)  # fmt: skip
    again = loc.locate([_seen(cell, camera, "big_bolt", (0.51, 0.2)), _seen(cell, camera, "big_bolt", (0.3, 0.2))],
                       depth, 0.1)  # fmt: skip
    assert {d.instance_id for d in first} == {"big_bolt_1", "big_bolt_2"}
    ids = {round(d.p_workplane[0], 2): d.instance_id for d in again}
    assert ids == {0.3: "big_bolt_1", 0.51: "big_bolt_2"}
    marker = loc.locate([_seen(cell, camera, "screwdriver", (0.4, 0.3), key=7)], depth, 0.2)
    assert marker[0].instance_id == "screwdriver_7"
    holes = camera.table_image().data.copy()
    holes[:] = 0  # no depth anywhere
    from modalities.geometry.depth import DepthImage

    assert loc.locate([_seen(cell, camera, "big_bolt", (0.3, 0.2))], DepthImage(holes, depth.scale_m), 0.3) == []
    assert loc.dropped["no_depth"] == 1


def test_perception_factories_build_what_the_cell_names(cell):
    from modalities.perception import build_detector, build_pose
    from modalities.pose.blazepose import BlazePose

    detector = build_detector(cell.perception.objects)
    assert isinstance(detector, ArucoObjectDetector) and detector.markers[9] == "screwdriver"
    assert isinstance(build_pose(cell.perception.pose), BlazePose)
    assert build_detector(None) is None
