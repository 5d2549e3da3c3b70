"""2-D body keypoints: the layouts of common pose estimators and OpenPose's JSON format.

Joint names are COCO's, from the person's own point of view (``right_wrist`` is the
operator's right wrist, which appears on the image's left when they face the camera).
Each layout maps those names to its indices; a layout without a joint (COCO-17 has no neck)
simply lacks the name.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.schema import ConfigError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class KeypointLayout:
    """A pose estimator's keypoint order.

    Attributes:
        name: the layout's id (``openpose18``, ``body25``, ``coco17``, ``blazepose33``).
        names: the joint name of each index (``""`` for indices we do not use).
    """

    name: str
    names: tuple[str, ...]

    @property
    def size(self) -> int:
        return len(self.names)

    def index(self, joint: str) -> int | None:
        """Index of ``joint`` in this layout, or None when the layout has no such joint."""
        try:
            return self.names.index(joint)
        except ValueError:
            return None


_OPENPOSE18 = (
    "nose", "neck", "right_shoulder", "right_elbow", "right_wrist", "left_shoulder",
    "left_elbow", "left_wrist", "right_hip", "right_knee", "right_ankle", "left_hip",
    "left_knee", "left_ankle", "right_eye", "left_eye", "right_ear", "left_ear",
)  # fmt: skip
_BODY25 = (
    "nose", "neck", "right_shoulder", "right_elbow", "right_wrist", "left_shoulder",
    "left_elbow", "left_wrist", "mid_hip", "right_hip", "right_knee", "right_ankle",
    "left_hip", "left_knee", "left_ankle", "right_eye", "left_eye", "right_ear", "left_ear",
    "left_big_toe", "left_small_toe", "left_heel", "right_big_toe", "right_small_toe",
    "right_heel",
)  # fmt: skip
_COCO17 = (
    "nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip",
    "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
)  # fmt: skip
_BLAZEPOSE33 = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye",
    "right_eye_outer", "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_pinky",
    "right_pinky", "left_index", "right_index", "left_thumb", "right_thumb", "left_hip",
    "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle", "left_heel",
    "right_heel", "left_foot_index", "right_foot_index",
)  # fmt: skip

LAYOUTS: dict[str, KeypointLayout] = {
    layout.name: layout
    for layout in (
        KeypointLayout("openpose18", _OPENPOSE18),
        KeypointLayout("body25", _BODY25),
        KeypointLayout("coco17", _COCO17),
        KeypointLayout("blazepose33", _BLAZEPOSE33),
    )
}


def layout(name: str) -> KeypointLayout:
    """The layout called ``name``; an unknown name is a ValueError listing the known ones."""
    try:
        return LAYOUTS[name]
    except KeyError:
        raise ValueError(f"unknown keypoint layout {name!r}, expected one of {', '.join(LAYOUTS)}") from None


@dataclass(frozen=True)
class Pose2D:
    """One person's keypoints in one image.

    Attributes:
        layout: the keypoint order.
        keypoints: (K, 3) rows ``(u, v, confidence)`` in pixels; missing keypoints may be
            given as (-1, -1, c), (0, 0, 0) or NaN, all treated as missing.
        person_id: the pose source's track id, or None to let the refinery track people.
    """

    layout: KeypointLayout
    keypoints: FloatArray
    person_id: int | None = None

    def __post_init__(self) -> None:
        k = np.asarray(self.keypoints, dtype=np.float64)
        if k.shape != (self.layout.size, 3):
            raise ValueError(f"layout {self.layout.name} needs ({self.layout.size}, 3) keypoints, got {k.shape}")
        object.__setattr__(self, "keypoints", k)


def read_openpose_json(path: str | Path, layout_name: str) -> list[Pose2D]:
    """Poses from OpenPose's JSON output (``people[].pose_keypoints_2d``: flat u, v, c).

    Raises:
        ConfigError: unreadable file, not OpenPose's format, or a keypoint count that does not
            match the layout.
    """
    source = str(path)
    try:
        data: Any = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(source, "", "a readable file", exc.strerror) from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(source, "", f"UTF-8 text (byte {exc.start} is not)") from exc
    except json.JSONDecodeError as exc:
        raise ConfigError(source, "", f"valid JSON ({exc})") from exc
    try:
        kp_layout = layout(layout_name)
    except ValueError as exc:
        raise ConfigError(source, "", str(exc)) from exc
    people = data.get("people") if isinstance(data, dict) else None
    if not isinstance(people, list):
        raise ConfigError(source, "people", "a list of people (OpenPose JSON)", people)
    poses = []
    for i, person in enumerate(people):
        key = f"people[{i}].pose_keypoints_2d"
        flat = person.get("pose_keypoints_2d") if isinstance(person, dict) else None
        if not isinstance(flat, list) or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in flat):
            raise ConfigError(source, key, "a flat list of numbers u, v, confidence", flat)
        if len(flat) != 3 * kp_layout.size:
            raise ConfigError(source, key, f"{3 * kp_layout.size} numbers for layout {kp_layout.name}", len(flat))
        rows = np.array(flat, dtype=np.float64).reshape(-1, 3)
        with np.errstate(invalid="ignore"):
            bad = np.flatnonzero(~np.isfinite(rows).all(axis=1) | (rows[:, 2] < 0) | (rows[:, 2] > 1)
                                 | (np.abs(rows[:, :2]) > MAX_PIXEL).any(axis=1))  # fmt: skip
        if bad.size:
            j = int(bad[0])
            expected = f"u, v within 1e5 px, a confidence in [0, 1] ({kp_layout.names[j]})"
            raise ConfigError(source, f"{key}[{3 * j}:{3 * j + 3}]", expected, rows[j].tolist())
        poses.append(Pose2D(kp_layout, rows, _person_id(source, f"people[{i}].person_id", person.get("person_id"))))
    return poses


MAX_PIXEL = 100_000  # no camera's image is this large; a keypoint farther out is nonsense
MAX_PERSON_ID = 2**31 - 1


def _person_id(source: str, key: str, value: Any) -> int | None:
    """OpenPose's ``person_id`` (a number, or a list of one): a track id from 0 to 2^31 - 1,
    or -1 (or absent) for "not tracked" (None)."""
    pid = value[0] if isinstance(value, list) and len(value) == 1 else value
    if pid is None or (isinstance(value, list) and not value):
        return None
    integral = isinstance(pid, int | float) and not isinstance(pid, bool) and math.isfinite(pid) and pid == int(pid)
    if not integral or not -1 <= pid <= MAX_PERSON_ID:
        raise ConfigError(source, key, f"a track id from 0 to {MAX_PERSON_ID}, or -1 (not tracked)", value)
    return None if pid == -1 else int(pid)


def openpose_json(poses: list[Pose2D]) -> dict[str, Any]:
    """The OpenPose JSON document of ``poses`` (what :func:`read_openpose_json` reads)."""
    return {
        "version": 1.3,
        "people": [
            {
                "person_id": [p.person_id if p.person_id is not None else -1],
                "pose_keypoints_2d": [round(float(v), 3) for v in p.keypoints.reshape(-1)],
            }
            for p in poses
        ],
    }
