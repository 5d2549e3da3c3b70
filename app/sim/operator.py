"""A simulated operator's skeleton: standing across the table, pointing with one arm.

A first body model (issue 4 adds the error models): joints in the workplane frame, the
pointing arm straight along the shoulder->target line so that the shoulder->wrist ray meets
the board exactly at the target; the other arm hangs by the side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from modalities.cell import OperatorBody

FloatArray = NDArray[np.float64]


def skeleton(body: OperatorBody, pointing: dict[str, ArrayLike] | None = None) -> dict[str, FloatArray]:
    """Joint positions (workplane frame, metres) of the operator.

    Args:
        body: where they stand and their measures.
        pointing: arm ("right"/"left") -> the (x, y) board point it points at (z = 0), or a
            (3,) point; arms not named hang down.
    """
    pointing = pointing or {}
    x0, y0 = body.position
    h = body.shoulder_height
    half = body.shoulder_width / 2
    # Facing the camera (towards -y): the right shoulder is on the low-x side.
    shoulders = {"right": np.array([x0 - half, y0, h]), "left": np.array([x0 + half, y0, h])}
    joints: dict[str, FloatArray] = {
        "neck": np.array([x0, y0, h + 0.05]),
        "nose": np.array([x0, y0 - 0.09, h + 0.22]),
        "right_eye": np.array([x0 - 0.03, y0 - 0.08, h + 0.25]),
        "left_eye": np.array([x0 + 0.03, y0 - 0.08, h + 0.25]),
        "right_hip": np.array([x0 - 0.15, y0 + 0.02, h - 0.50]),
        "left_hip": np.array([x0 + 0.15, y0 + 0.02, h - 0.50]),
    }
    reach = body.upper_arm + body.forearm
    for arm, shoulder in shoulders.items():
        joints[f"{arm}_shoulder"] = shoulder
        if arm in pointing:
            target = np.asarray(pointing[arm], dtype=np.float64)
            target = np.append(target, 0.0) if target.shape == (2,) else target
            direction = (target - shoulder) / np.linalg.norm(target - shoulder)
        else:
            direction = np.array([0.0, 0.08, -1.0]) / np.hypot(0.08, 1.0)
        joints[f"{arm}_elbow"] = shoulder + body.upper_arm * direction
        joints[f"{arm}_wrist"] = shoulder + reach * direction
    return joints


@dataclass(frozen=True)
class PointingError:
    """How far the operator's pointing is off the intended spot, on the board.

    ``overshoot``: fraction of the shoulder-to-target distance (on the board) added along the
    pointing direction; ``lateral_m``: sideways offset, positive to the operator's right for
    the right hand and mirrored for the left; ``noise_m``: per-frame wrist jitter (metres).
    """

    overshoot: float = 0.0
    lateral_m: float = 0.0
    noise_m: float = 0.0
    bias_m: float = 0.0  # a constant overshoot along the pointing direction

    @staticmethod
    def exact() -> PointingError:
        return PointingError()

    @staticmethod
    def paper(hand: str, dominant: str = "right") -> PointingError:
        """A first model of the paper's figures (mostly bias: far targets overshoot; the
        non-dominant hand about twice as far off, mirrored). The evaluation issue fits it."""
        if hand == dominant:
            return PointingError(overshoot=0.05, lateral_m=0.01, noise_m=0.004)
        return PointingError(overshoot=0.10, lateral_m=0.025, noise_m=0.006)

    def aim(
        self, body: OperatorBody, arm: str, target_xy: tuple[float, float], rng: np.random.Generator | None
    ) -> FloatArray:
        """The board point (3,) the arm actually points at, one frame."""
        shoulder = skeleton(body)[f"{arm}_shoulder"][:2]
        t = np.asarray(target_xy, dtype=np.float64)
        along = t - shoulder
        distance = float(np.linalg.norm(along))
        along = along / distance if distance > 1e-9 else np.array([0.0, -1.0])
        right_of_operator = np.array([along[1], -along[0]])  # the pointing direction turned clockwise
        if arm == "left":
            right_of_operator = -right_of_operator
        p = t + (self.overshoot * distance + self.bias_m) * along + self.lateral_m * right_of_operator
        if self.noise_m and rng is not None:
            p = p + rng.normal(0.0, self.noise_m, 2)
        return np.array([p[0], p[1], 0.0])
