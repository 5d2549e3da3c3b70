import warnings

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from modalities.geometry.transform import look_at
from modalities.schema import ConfigError
from modalities.workplane import Workplane, WorkplaneError

BOARD = np.array([[0, 0, 0], [0, 0.6, 0], [0.8, 0.6, 0], [0.8, 0, 0]], dtype=float)


def test_frame_follows_the_corners(true_workplane, cell):
    wp = true_workplane
    t = wp.camera_from_workplane
    assert np.allclose(t.translation, wp.corners_camera[0])
    x, y, z = t.rotation.T
    assert np.allclose(x, (wp.corners_camera[3] - wp.corners_camera[0]) / 0.8, atol=1e-9)
    assert np.allclose(y, (wp.corners_camera[1] - wp.corners_camera[0]) / 0.6, atol=1e-9)
    assert np.dot(z, -wp.corners_camera[0]) > 0  # the normal points at the camera
    assert np.allclose(wp.outline_workplane, BOARD[:, :2], atol=1e-9)
    assert wp.size_m == pytest.approx((0.8, 0.6))
    # the frame as the cell defines it
    assert np.allclose(t.as_matrix(), cell.camera.camera_from_workplane.as_matrix(), atol=1e-9)


@st.composite
def camera_poses(draw):
    position = [draw(st.floats(-0.5, 1.3)), draw(st.floats(-1.5, -0.3)), draw(st.floats(0.5, 2.0))]
    target = [draw(st.floats(0.1, 0.7)), draw(st.floats(0.1, 0.5)), 0.0]
    return look_at(position, target).inverse()


@given(camera_poses())
@settings(max_examples=60)
def test_board_corners_come_back_in_the_workplane_frame(camera_from_board):
    wp = Workplane.from_corners(camera_from_board.apply(BOARD))
    assert np.allclose(wp.workplane_from_camera(wp.corners_camera), BOARD, atol=1e-9)
    q = wp.camera_from_workplane.quaternion_xyzw
    assert np.isclose(np.linalg.norm(q), 1.0)
    assert wp.contains([(0.4, 0.3), (0.79, 0.01)]).all()
    assert not wp.contains([(-0.01, 0.3), (0.4, 0.61)]).any()


def test_containment_uses_the_polygon_not_the_camera_box():
    # A camera looking at the board from a corner: board points and points off the board share
    # the camera-frame bounding box of the corners (what the reference tested).
    camera_from_board = look_at([1.3, -0.7, 1.0], [0.4, 0.3, 0.0]).inverse()
    wp = Workplane.from_corners(camera_from_board.apply(BOARD))
    lo, hi = wp.corners_camera.min(axis=0), wp.corners_camera.max(axis=0)
    xy = np.random.default_rng(0).uniform([-0.4, -0.4], [1.2, 1.0], (4000, 2))
    off_board = xy[(xy[:, 0] < 0) | (xy[:, 0] > 0.8) | (xy[:, 1] < 0) | (xy[:, 1] > 0.6)]
    p_camera = camera_from_board.apply(np.column_stack([off_board, np.zeros(len(off_board))]))
    in_box = np.all((p_camera >= lo) & (p_camera <= hi), axis=1)
    assert in_box.sum() > 10  # the box would accept these
    assert not wp.contains(off_board[in_box]).any()


def test_mirrored_corner_order_is_refused(true_workplane):
    c = true_workplane.corners_camera
    with pytest.raises(WorkplaneError, match="mirrored"):
        Workplane.from_corners(c[[3, 2, 1, 0]])


def test_a_corner_kilometres_away_is_refused_without_a_numpy_warning(true_workplane):
    """Found by the workplane fuzzer: a corner at 1e200 m overflowed numpy's norm (a warning on
    standard error) before the plane fit refused it."""
    c = true_workplane.corners_camera.copy()
    c[0, 1] = 1e200
    with warnings.catch_warnings(), pytest.raises(WorkplaneError, match="corners must lie within 20 m of the camera"):
        warnings.simplefilter("error")
        Workplane.from_corners(c)
    c[0, 1] = 19.0  # far, but what a camera sees: the plane's own checks answer
    with pytest.raises(WorkplaneError, match="corners are not planar"):
        Workplane.from_corners(c)


def test_a_board_reaching_behind_the_camera_is_refused(true_workplane):
    c = true_workplane.corners_camera.copy()
    nearest = int(np.argmin(c[:, 2]))
    c[:, 2] -= c[nearest, 2] + 0.05  # the board moved towards the camera until one corner is 5 cm behind it
    name = ("lower_left", "upper_left", "upper_right", "lower_right")[nearest]
    with pytest.raises(WorkplaneError, match=rf"{name} corner is not in front of the camera: z = -0\.050 m"):
        Workplane.from_corners(c)


def test_non_planar_corners_are_refused(true_workplane):
    c = true_workplane.corners_camera.copy()
    c[2] += true_workplane.normal_camera * 0.08
    with pytest.raises(WorkplaneError, match="not planar"):
        Workplane.from_corners(c)


def test_non_rectangular_corners_are_refused(true_workplane):
    c = true_workplane.corners_camera.copy()
    c[[1, 2]] = c[[2, 1]]  # a bow tie
    with pytest.raises(WorkplaneError, match="rectangular"):
        Workplane.from_corners(c)
    c = true_workplane.corners_camera.copy()
    c[2] = c[1] + 0.5 * (c[2] - c[1])  # upper edge half as long
    with pytest.raises(WorkplaneError, match="upper edge"):
        Workplane.from_corners(c)


def test_save_and_load_round_trip(tmp_path, true_workplane):
    path = tmp_path / "workplane.yaml"
    true_workplane.save(path)
    back = Workplane.load(path)
    assert np.allclose(back.corners_camera, true_workplane.corners_camera, atol=1e-6)
    assert np.allclose(
        back.camera_from_workplane.as_matrix(),
        true_workplane.camera_from_workplane.as_matrix(),
        atol=1e-6,
    )


def test_a_file_edited_inconsistently_names_the_key(tmp_path, true_workplane):
    data = {"workplane": true_workplane.to_dict()}
    data["workplane"]["normal_camera"] = [0.0, 0.0, 1.0]
    path = tmp_path / "edited.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as err:
        Workplane.load(path)
    assert err.value.key == "workplane.normal_camera" and str(path) in str(err.value)


def test_a_file_with_three_corners_names_the_key(tmp_path, true_workplane):
    path = tmp_path / "three.yaml"
    path.write_text(yaml.safe_dump({"workplane": {"corners_camera": true_workplane.corners_camera[:3].tolist()}}))
    with pytest.raises(ConfigError) as err:
        Workplane.load(path)
    assert err.value.key == "workplane.corners_camera"


def test_camera_workplane_base_chain(true_workplane, cell):
    base_from_workplane = cell.robot.base_from_workplane
    base_from_camera = true_workplane.base_from_camera(base_from_workplane)
    p_workplane = np.array([0.4, 0.3, 0.0])
    p_camera = true_workplane.camera_from_workplane.apply(p_workplane)
    assert np.allclose(base_from_camera.apply(p_camera), base_from_workplane.apply(p_workplane))
    assert np.allclose(base_from_workplane.apply(p_workplane), [0.5, 0.0, 0.0])  # the board centre


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (lambda w: w.update(size_m=[2.0, 0.6]), "workplane.size_m"),  # contradicts the corners
        (lambda w: w.update(size_m="banana"), "workplane.size_m"),
        (lambda w: w["camera_from_workplane"].update(quaternion_xyzw=[0, 0, 0, 0]),
         "workplane.camera_from_workplane.quaternion_xyzw"),
        (lambda w: w.update(planarity_rms_m=float("nan")), "workplane.planarity_rms_m"),
        (lambda w: w.update(planarity_max_m=1e200), "workplane.planarity_max_m"),  # not what the corners give
        (lambda w: w.update(planarity_rms_m=0.05), "workplane.planarity_rms_m"),
        (lambda w: w["camera_from_workplane"].update(quaternion_xyzw=[1e300, 0, 0, 1]),
         "workplane.camera_from_workplane.quaternion_xyzw"),  # no numpy overflow warning before the error
        (lambda w: w["camera_from_workplane"].update(quaternion_xyzw=[0.5, 0, 0, 0.5]),
         "workplane.camera_from_workplane.quaternion_xyzw"),  # not what calibrate writes: a unit one
    ],
)  # fmt: skip
def test_derived_fields_of_a_workplane_file_are_checked(tmp_path, true_workplane, edit, key):
    data = {"workplane": true_workplane.to_dict()}
    edit(data["workplane"])
    path = tmp_path / "edited.yaml"
    path.write_text(yaml.safe_dump(data))
    with warnings.catch_warnings(), pytest.raises(ConfigError) as err:
        warnings.simplefilter("error")  # nothing on stderr but the one line
        Workplane.load(path)
    assert err.value.key == key and str(path) in str(err.value)
