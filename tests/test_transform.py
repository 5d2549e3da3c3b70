import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modalities.geometry.transform import (
    RigidTransform,
    look_at,
    quaternion_from_rotation,
    rotation_from_quaternion,
)

finite = st.floats(-5, 5, allow_nan=False, allow_infinity=False)
quaternions = st.tuples(finite, finite, finite, finite).filter(lambda q: np.linalg.norm(q) > 0.1)
vectors = st.tuples(finite, finite, finite)
poses = st.builds(lambda t, q: RigidTransform.from_quaternion(t, q), vectors, quaternions)


@given(quaternions)
def test_quaternion_round_trip_up_to_sign(q):
    r = rotation_from_quaternion(q)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-9)
    assert np.isclose(np.linalg.det(r), 1.0)
    q2 = quaternion_from_rotation(r)
    qn = np.asarray(q) / np.linalg.norm(q)
    assert np.allclose(q2, qn, atol=1e-7) or np.allclose(q2, -qn, atol=1e-7)
    assert q2[3] >= 0


@given(poses, st.lists(vectors, min_size=1, max_size=5))
def test_inverse_undoes_apply(a_from_b, points):
    p = np.array(points)
    assert np.allclose(a_from_b.inverse().apply(a_from_b.apply(p)), p, atol=1e-9)
    assert np.allclose((a_from_b @ a_from_b.inverse()).as_matrix(), np.eye(4), atol=1e-9)


@given(poses, poses, poses, vectors)
@settings(max_examples=50)
def test_composition_is_associative_and_matches_matrices(a, b, c, p):
    left, right = (a @ b) @ c, a @ (b @ c)
    assert np.allclose(left.as_matrix(), right.as_matrix(), atol=1e-9)
    assert np.allclose((a @ b).apply(p), a.apply(b.apply(p)), atol=1e-9)
    assert np.allclose((a @ b).as_matrix(), a.as_matrix() @ b.as_matrix(), atol=1e-9)


def test_rpy_is_fixed_axis_roll_pitch_yaw():
    yaw = RigidTransform.from_rpy([0, 0, 0], [0, 0, np.pi / 2])
    assert np.allclose(yaw.apply([1, 0, 0]), [0, 1, 0])
    roll = RigidTransform.from_rpy([0, 0, 0], [np.pi / 2, 0, 0])
    assert np.allclose(roll.apply([0, 1, 0]), [0, 0, 1])
    both = RigidTransform.from_rpy([0, 0, 0], [0.3, -0.2, 1.1])
    expected = (
        RigidTransform.from_rpy([0, 0, 0], [0, 0, 1.1])
        @ RigidTransform.from_rpy([0, 0, 0], [0, -0.2, 0])
        @ RigidTransform.from_rpy([0, 0, 0], [0.3, 0, 0])
    )
    assert np.allclose(both.rotation, expected.rotation)


def test_look_at_gives_an_optical_frame():
    world_from_camera = look_at([0, -1, 1], [0, 0, 0])
    forward = world_from_camera.apply_vector([0, 0, 1])
    assert np.allclose(forward, np.array([0, 1, -1]) / np.sqrt(2))
    down = world_from_camera.apply_vector([0, 1, 0])
    assert down[2] < 0  # image y points down in the world


@pytest.mark.parametrize(
    "rotation",
    [np.diag([1.0, 1.0, -1.0]), np.ones((3, 3)), np.eye(2), np.full((3, 3), np.nan)],
)
def test_invalid_rotations_are_refused_with_the_value(rotation):
    with pytest.raises(ValueError, match="rotation"):
        RigidTransform(rotation, np.zeros(3))


def test_zero_quaternion_is_refused():
    with pytest.raises(ValueError, match="quaternion"):
        rotation_from_quaternion([0, 0, 0, 0])
