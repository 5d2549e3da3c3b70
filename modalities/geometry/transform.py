"""Rigid transforms between frames (rotation matrix + translation), with quaternions.

``A_from_B.apply(p_B) == p_A``; ``A_from_B @ B_from_C == A_from_C``. Quaternions are in ROS
order ``(x, y, z, w)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class RigidTransform:
    """A proper rigid motion ``p_to = rotation @ p_from + translation``.

    Attributes:
        rotation: (3, 3) rotation matrix, orthonormal with determinant +1.
        translation: (3,) translation in metres, the origin of ``from`` seen in ``to``.
    """

    rotation: FloatArray
    translation: FloatArray

    def __post_init__(self) -> None:
        rotation = np.asarray(self.rotation, dtype=np.float64)
        translation = np.asarray(self.translation, dtype=np.float64).reshape(-1)
        if rotation.shape != (3, 3) or not np.all(np.isfinite(rotation)):
            raise ValueError(f"rotation must be a finite 3x3 matrix, got {rotation!r}")
        if translation.shape != (3,) or not np.all(np.isfinite(translation)):
            raise ValueError(f"translation must be 3 finite numbers, got {translation!r}")
        if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6):
            raise ValueError(f"rotation must be orthonormal, got {rotation.tolist()}")
        if np.linalg.det(rotation) < 0:
            raise ValueError(f"rotation must have determinant +1 (a reflection?), got {rotation}")
        rotation.setflags(write=False)
        translation.setflags(write=False)
        object.__setattr__(self, "rotation", rotation)
        object.__setattr__(self, "translation", translation)

    @staticmethod
    def identity() -> RigidTransform:
        return RigidTransform(np.eye(3), np.zeros(3))

    @staticmethod
    def from_quaternion(translation: ArrayLike, quaternion_xyzw: ArrayLike) -> RigidTransform:
        return RigidTransform(rotation_from_quaternion(quaternion_xyzw), np.asarray(translation))

    @staticmethod
    def from_rpy(translation: ArrayLike, rpy_rad: ArrayLike) -> RigidTransform:
        """Fixed-axis roll (x), pitch (y), yaw (z), as ROS/URDF: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
        roll, pitch, yaw = (float(a) for a in np.asarray(rpy_rad, dtype=np.float64))
        cr, sr, cp, sp, cy, sy = (
            np.cos(roll),
            np.sin(roll),
            np.cos(pitch),
            np.sin(pitch),
            np.cos(yaw),
            np.sin(yaw),
        )
        rotation = np.array(
            [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ]
        )
        return RigidTransform(rotation, np.asarray(translation))

    @staticmethod
    def from_matrix(matrix: ArrayLike) -> RigidTransform:
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (4, 4) or not np.allclose(m[3], [0, 0, 0, 1]):
            raise ValueError(f"expected a 4x4 homogeneous matrix, got {m!r}")
        return RigidTransform(m[:3, :3], m[:3, 3])

    def as_matrix(self) -> FloatArray:
        """(4, 4) homogeneous matrix."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.translation
        return m

    @property
    def quaternion_xyzw(self) -> FloatArray:
        return quaternion_from_rotation(self.rotation)

    def apply(self, points: ArrayLike) -> FloatArray:
        """Map points (..., 3) from the ``from`` frame into the ``to`` frame."""
        p = np.asarray(points, dtype=np.float64)
        return p @ self.rotation.T + self.translation

    def apply_vector(self, vectors: ArrayLike) -> FloatArray:
        """Rotate free vectors (..., 3) (directions, normals); no translation."""
        return np.asarray(vectors, dtype=np.float64) @ self.rotation.T

    def inverse(self) -> RigidTransform:
        r_t = self.rotation.T
        return RigidTransform(r_t, -r_t @ self.translation)

    def __matmul__(self, other: RigidTransform) -> RigidTransform:
        """``A_from_B @ B_from_C -> A_from_C``."""
        return RigidTransform(self.rotation @ other.rotation, self.rotation @ other.translation + self.translation)


def rotation_from_quaternion(quaternion_xyzw: ArrayLike) -> FloatArray:
    """(3, 3) rotation of a quaternion (x, y, z, w); it is normalised, a zero one is an error."""
    q = np.asarray(quaternion_xyzw, dtype=np.float64).reshape(-1)
    if q.shape != (4,) or not np.isfinite(q).all() or not np.abs(q).max() >= 1e-9:
        raise ValueError(f"quaternion must be 4 finite numbers (x, y, z, w), not zero; got {q!r}")
    q = q / np.abs(q).max()  # its norm, then, never overflows (1e300) nor underflows
    x, y, z, w = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_rotation(rotation: ArrayLike) -> FloatArray:
    """Unit quaternion (x, y, z, w) with w >= 0 of a (3, 3) rotation matrix (Shepperd's method)."""
    m = np.asarray(rotation, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s]
    quat = np.asarray(q)
    quat /= np.linalg.norm(quat)
    return -quat if quat[3] < 0 else quat


def look_at(position: ArrayLike, target: ArrayLike, up: ArrayLike = (0, 0, 1)) -> RigidTransform:
    """``world_from_camera`` of an optical-frame camera (z forward, x right, y down) at
    ``position`` looking at ``target``, with ``up`` (world frame) pointing up in the image."""
    p = np.asarray(position, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - p
    if np.linalg.norm(z) < 1e-9:
        raise ValueError(f"look_at target equals the position {p.tolist()}")
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError(f"look_at direction {z.tolist()} is parallel to up {np.asarray(up).tolist()}")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(np.column_stack([x, y, z]), p)
