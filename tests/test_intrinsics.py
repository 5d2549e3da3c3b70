import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from modalities.geometry.intrinsics import CameraIntrinsics, DistortionModel
from modalities.schema import ConfigError

small = st.floats(-0.05, 0.05)
# points seen in the image: x/z and y/z within the 1280 x 720 field of view
points = st.builds(
    lambda x, y, z: (x * z, y * z, z),
    st.floats(-0.69, 0.69),
    st.floats(-0.39, 0.39),
    st.floats(0.3, 4.0),
)


@given(
    st.sampled_from(list(DistortionModel)),
    st.tuples(small, small, st.floats(-0.003, 0.003), st.floats(-0.003, 0.003), small),
    points,
)
def test_deproject_inverts_project(model, coeffs, p):
    k = CameraIntrinsics(1280, 720, 920.0, 915.0, 640.3, 358.9, model, coeffs)
    uv = k.project(np.array(p))
    back = k.deproject(uv, p[2])
    assert np.allclose(back, p, atol=1e-6)


def test_brown_conrady_projects_like_opencv():
    k = CameraIntrinsics(
        1280,
        720,
        920.0,
        921.0,
        640.0,
        360.0,
        DistortionModel.BROWN_CONRADY,
        (0.08, -0.05, 0.001, -0.002, 0.01),
    )
    p = np.random.default_rng(3).uniform([-0.5, -0.3, 0.5], [0.5, 0.3, 2.0], (200, 3))
    expected, _ = cv2.projectPoints(p, np.zeros(3), np.zeros(3), k.camera_matrix, np.array(k.coeffs))
    assert np.allclose(k.project(p), expected[:, 0], atol=1e-6)


def test_points_behind_the_camera_project_to_nan():
    k = CameraIntrinsics(640, 480, 500, 500, 320, 240)
    assert np.all(np.isnan(k.project([0.1, 0.1, -1.0])))


CAMERA_INFO = """\
image_width: 1280
image_height: 720
camera_name: st_cam
camera_matrix:
  rows: 3
  cols: 3
  data: [912.5, 0.0, 641.2, 0.0, 911.8, 362.7, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.1, -0.2, 0.001, 0.002, 0.05]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [912.5, 0, 641.2, 0, 0, 911.8, 362.7, 0, 0, 0, 1, 0]
"""


def test_reads_ros_camera_info_yaml(tmp_path):
    path = tmp_path / "camera_info.yaml"
    path.write_text(CAMERA_INFO)
    k = CameraIntrinsics.from_file(path)
    assert (k.width, k.height, k.fx, k.fy, k.ppx, k.ppy) == (1280, 720, 912.5, 911.8, 641.2, 362.7)
    assert k.model is DistortionModel.BROWN_CONRADY
    assert k.coeffs == (0.1, -0.2, 0.001, 0.002, 0.05)


def test_reads_flat_realsense_yaml_and_round_trips(tmp_path):
    k = CameraIntrinsics(
        848,
        480,
        610.1,
        609.9,
        423.2,
        239.8,
        DistortionModel.INVERSE_BROWN_CONRADY,
        (0.01, 0, 0, 0, 0),
    )
    import yaml

    path = tmp_path / "intrinsics.yaml"
    path.write_text(yaml.safe_dump(k.to_dict()))
    assert CameraIntrinsics.from_file(path) == k


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("width: 640\nheight: 480\nfy: 500\nppx: 320\nppy: 240\n", "fx"),
        ("width: 640\nheight: 480\nfx: -5\nfy: 500\nppx: 320\nppy: 240\n", "fx"),
        ("width: 640\nheight: 480\nfx: 5\nfy: 500\nppx: 320\nppy: 240\nmodel: fisheye9\n", "model"),
        ("width: 640\nheight: 480\nfx: 5\nfy: 500\nppx: 320\nppy: 240\nfocal: 3\n", "focal"),
        (
            CAMERA_INFO.replace(
                "rows: 3\n  cols: 3\n  data: [912.5, 0.0, 641.2, 0.0, 911.8, 362.7, 0.0, 0.0, 1.0]",
                "rows: 3\n  cols: 3\n  data: [1, 2]",
            ),
            "camera_matrix.data",
        ),
        (
            CAMERA_INFO.replace("0.0, 0.0, 1.0]", "0.0, 0.0, 2.0]"),  # K[2][2] must be 1
            "camera_matrix",
        ),
        (
            CAMERA_INFO.replace("[912.5, 0.0,", "[912.5, 3.0,"),  # skew
            "camera_matrix",
        ),
    ],
)
def test_bad_intrinsics_name_the_file_and_key(tmp_path, text, key):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        CameraIntrinsics.from_file(path)
    assert str(path) in str(err.value)
    assert err.value.key == key


def test_missing_intrinsics_file_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="readable file"):
        CameraIntrinsics.from_file(tmp_path / "nope.yaml")


def test_writes_ros_camera_info_that_reads_back_and_refuses_what_it_cannot_hold(tmp_path):
    import yaml

    k = CameraIntrinsics(1280, 720, 912.5, 911.8, 641.2, 362.7, DistortionModel.BROWN_CONRADY,
                         (0.1, -0.2, 0.001, 0.002, 0.05))  # fmt: skip
    path = tmp_path / "camera_info.yaml"
    path.write_text(yaml.safe_dump(k.to_camera_info()))
    assert CameraIntrinsics.from_file(path) == k
    plain = CameraIntrinsics(640, 480, 600.0, 600.0, 320.0, 240.0)
    path.write_text(yaml.safe_dump(plain.to_camera_info()))
    assert CameraIntrinsics.from_file(path) == plain
    realsense = CameraIntrinsics(848, 480, 610.1, 609.9, 423.2, 239.8, DistortionModel.INVERSE_BROWN_CONRADY,
                                 (0.01, 0, 0, 0, 0))  # fmt: skip
    with pytest.raises(ValueError, match="no inverse_brown_conrady distortion"):
        realsense.to_camera_info()


def test_distortion_that_folds_the_image_is_refused_naming_the_coefficients():
    from modalities.geometry.intrinsics import CameraIntrinsics, DistortionModel

    webcam = (-0.3, 0.1, 0.001, -0.001, 0.0)  # a typical barrel lens: one to one over the image
    # k1 = -5: 1 + 3 k1 r^2 = 0 at r = 1/sqrt(15) = 0.258, inside the corners (0.667); the check steps 0.0007
    for model in (DistortionModel.BROWN_CONRADY, DistortionModel.INVERSE_BROWN_CONRADY):
        CameraIntrinsics(640, 480, 600.0, 600.0, 320.0, 240.0, model, webcam)
        with pytest.raises(
            ValueError, match=r"coeffs \[-5.0, 0.0, 0.0, 0.0, 0.0\] fold the image: .* stops growing at 0\.25[89]"
        ):
            CameraIntrinsics(640, 480, 600.0, 600.0, 320.0, 240.0, model, (-5.0, 0.0, 0.0, 0.0, 0.0))


def test_a_point_beyond_where_the_lens_model_turns_projects_to_nan_without_a_warning():
    """The webcam's polynomial turns at r = 1/sqrt(0.9) (normalised, undistorted) in
    Brown-Conrady: a point seen 60 degrees off the axis is beyond it, and one all but 90
    degrees off made numpy overflow; both are NaN, quietly. A point inside the image projects."""
    import math
    import warnings

    webcam = (-0.3, 0.0, 0.0, 0.0, 0.0)
    k = CameraIntrinsics(640, 480, 600.0, 600.0, 320.0, 240.0, DistortionModel.BROWN_CONRADY, webcam)
    assert k.reach == pytest.approx(1 / math.sqrt(0.9), abs=1e-2)  # 1 - 3 * 0.3 r^2 = 0
    inside, beyond, far = [0.2, 0.1, 1.0], [math.tan(math.radians(60)), 0.0, 1.0], [1e150, 1e150, 1e-3]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        uv = k.project(np.array([inside, beyond, far]))
    assert np.all(np.isfinite(uv[0])) and np.all(np.isnan(uv[1:]))
    none = CameraIntrinsics(640, 480, 600.0, 600.0, 320.0, 240.0)
    assert np.all(np.isfinite(none.project(beyond)))  # a pinhole reaches everything in front of it


def test_coefficients_no_lens_has_are_refused_and_a_strong_barrel_lens_is_not():
    """Found by the cell-file fuzzer: a k3 of 1e100 passes the radial check (the polynomial
    grows) and then every projection overflows; so does a tangential coefficient of 1e30, and
    a k1 of 5 whose inverse diverges. Each is refused, naming the coefficients and a pixel;
    a strong barrel lens, whose inverse ends 1 px off at the corners, is a lens."""
    import warnings

    for model in (DistortionModel.BROWN_CONRADY, DistortionModel.INVERSE_BROWN_CONRADY,
                  DistortionModel.MODIFIED_BROWN_CONRADY):  # fmt: skip
        # 1e307 overflows already in the radial check's polynomial: refused without a warning all the same
        for coeffs in ((0.0, 0.0, 0.0, 0.0, 1e100), (0.0, 0.0, 0.0, 0.0, 1e307), (0.1, 0.0, 0.0, 1e30, 0.0),
                       (5.0, 0.0, 0.0, 0.0, 0.0)):  # fmt: skip
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # refused without a numpy warning on the way
                refused = r"coeffs \[.*\] describe no lens over the 1280x720 image: its pixel \(0, 0\), undistorted"
                with pytest.raises(ValueError, match=refused):
                    CameraIntrinsics(1280, 720, 900.0, 900.0, 640.0, 360.0, model, coeffs)
        barrel = CameraIntrinsics(1280, 720, 900.0, 900.0, 640.0, 360.0, model, (-0.4, 0.2, 0.0, 0.0, -0.05))
        assert np.all(np.isfinite(barrel.project([0.3, 0.2, 1.0])))
