import cv2
import numpy as np
import pytest

from modalities.calibration import (
    CalibrationError,
    corners_from_aruco,
    corners_from_pixels,
    marker_centre,
)
from modalities.geometry.depth import DepthImage


@pytest.fixture(scope="module")
def truth(cell):
    return cell.camera.camera_from_workplane.apply(cell.board.corners_workplane)


@pytest.fixture(scope="module")
def noisy_images(camera, cell):
    rng = np.random.default_rng(7)
    return [camera.render_board(cell.board, blur_px=1.0, noise=4.0, rng=rng) for _ in range(3)]


@pytest.fixture(scope="module")
def noisy_depth(camera):
    return camera.render_depth(noise_m=0.002, rng=np.random.default_rng(8))


def test_rgbd_aruco_corners_within_5_mm(cell, noisy_images, noisy_depth, truth):
    found = corners_from_aruco(noisy_images, cell.camera.intrinsics, depths=[noisy_depth])
    errors = np.linalg.norm(found.corners_camera - truth, axis=1)
    assert errors.max() < 0.005, errors
    assert found.detections == (3, 3, 3, 3)
    assert found.method == "depth"


def test_monocular_aruco_corners_are_rougher_but_close(cell, noisy_images, noisy_depth, truth):
    mono = corners_from_aruco(noisy_images, cell.camera.intrinsics)
    rgbd = corners_from_aruco(noisy_images, cell.camera.intrinsics, depths=[noisy_depth])
    mono_err = np.linalg.norm(mono.corners_camera - truth, axis=1)
    rgbd_err = np.linalg.norm(rgbd.corners_camera - truth, axis=1)
    assert mono.method == "pose"
    assert mono_err.max() < 0.10, mono_err  # small markers far away: centimetres
    assert mono_err.mean() > rgbd_err.mean()


def test_marker_centre_is_where_the_diagonals_cross():
    square = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], dtype=float)
    assert marker_centre(square) == pytest.approx([2, 2])
    trapezoid = np.array([[0, 0], [4, 0], [3, 2], [1, 2]], dtype=float)
    c = marker_centre(trapezoid)
    assert c[1] == pytest.approx(4 / 3)  # not the corners' mean, 1.0


def test_a_missing_marker_is_named(cell, camera):
    image = camera.render_board(cell.board)
    corner = cell.camera.intrinsics.project(cell.camera.camera_from_workplane.apply([0.8, 0.6, 0]))
    cv2.circle(image, (round(corner[0]), round(corner[1])), 40, (128, 128, 128), -1)  # hide 102
    with pytest.raises(CalibrationError, match=r"102 \(upper_right\)"):
        corners_from_aruco([image], cell.camera.intrinsics)


def test_a_marker_centre_without_depth_is_named(cell, camera):
    image = camera.render_board(cell.board)
    depth = camera.render_depth()
    centre = cell.camera.intrinsics.project(cell.camera.camera_from_workplane.apply([0.0, 0.0, 0]))
    data = depth.data.copy()
    u, v = round(centre[0]), round(centre[1])
    data[v - 5 : v + 6, u - 5 : u + 6] = 0
    with pytest.raises(CalibrationError, match=r"marker 100 \(lower_left\).*no valid depth"):
        corners_from_aruco([image], cell.camera.intrinsics, depths=[DepthImage(data, depth.scale_m)])


def test_clicked_corners_tolerate_holes_at_the_pixel(cell, camera, truth):
    depth = camera.render_depth(noise_m=0.002, rng=np.random.default_rng(3))
    pixels = cell.camera.intrinsics.project(truth)
    data = depth.data.copy()
    for u, v in np.rint(pixels).astype(int):
        data[v, u] = 0  # a hole exactly where the user clicked
    corners = corners_from_pixels(pixels, DepthImage(data, depth.scale_m), cell.camera.intrinsics)
    assert np.linalg.norm(corners - truth, axis=1).max() < 0.005


def test_clicked_corner_outside_the_image_or_without_depth(cell, camera):
    depth = camera.render_depth()
    with pytest.raises(CalibrationError, match=r"upper_left corner pixel .* outside"):
        corners_from_pixels([(10, 10), (2000, 10), (30, 30), (40, 40)], depth, cell.camera.intrinsics)
    data = depth.data.copy()
    data[:20, :20] = 0
    with pytest.raises(CalibrationError, match=r"lower_left corner pixel .* no valid depth"):
        corners_from_pixels([(5, 5), (600, 600), (700, 600), (700, 650)], DepthImage(data), cell.camera.intrinsics)


@pytest.mark.parametrize(
    ("position", "look_at_point"),
    [([0.4, -0.6, 1.2], [0.4, 0.35, 0.0]), ([1.1, -0.5, 0.9], [0.45, 0.3, 0.0]), ([-0.2, -0.7, 1.0], [0.35, 0.3, 0.0])],
)
def test_rgbd_aruco_at_other_camera_poses(cell, position, look_at_point):
    from app.sim.camera import SimulatedCamera
    from modalities.geometry.transform import look_at

    camera_from_workplane = look_at(position, look_at_point).inverse()
    camera = SimulatedCamera(cell.camera.intrinsics, camera_from_workplane)
    rng = np.random.default_rng(11)
    images = [camera.render_board(cell.board, blur_px=1.2, noise=5.0, rng=rng) for _ in range(2)]
    depth = camera.render_depth(noise_m=0.002, rng=rng)
    found = corners_from_aruco(images, cell.camera.intrinsics, depths=[depth])
    truth = camera_from_workplane.apply(cell.board.corners_workplane)
    assert np.linalg.norm(found.corners_camera - truth, axis=1).max() < 0.005
