"""A simulated operator's skeleton: standing across the table, pointing with one arm.

Joints in the workplane frame, the pointing arm straight along the shoulder->target line so
that the shoulder->wrist ray meets the board exactly at the target (the pointing error is
added to the target, :class:`PointingError`); the other arm hangs by the side.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from modalities.cell import OperatorBody
from modalities.schema import Section, load_yaml

FloatArray = NDArray[np.float64]


def shoulder_xy(body: OperatorBody, arm: str) -> FloatArray:
    """Where the ``arm``'s shoulder is over the board (workplane x, y): facing the camera
    (towards -y), the right shoulder is on the low-x side."""
    x0, y0 = body.position
    half = body.shoulder_width / 2
    return np.array([x0 - half if arm == "right" else x0 + half, y0])


def skeleton(body: OperatorBody, pointing: dict[str, ArrayLike] | None = None) -> dict[str, FloatArray]:
    """Joint positions (workplane frame, metres) of the operator.

    Args:
        body: where they stand and their measures.
        pointing: arm ("right"/"left") -> the (x, y) board point it points at (z = 0), or a
            (3,) point; arms not named hang down.
    """
    joints = resting_skeleton(body)
    for arm, target in (pointing or {}).items():
        joints[f"{arm}_elbow"], joints[f"{arm}_wrist"] = pointing_arm(body, arm, target)
    return joints


def resting_skeleton(body: OperatorBody) -> dict[str, FloatArray]:
    """The operator's joints (workplane frame, metres) with both arms hanging down."""
    x0, y0 = body.position
    h = body.shoulder_height
    joints: dict[str, FloatArray] = {
        "neck": np.array([x0, y0, h + 0.05]),
        "nose": np.array([x0, y0 - 0.09, h + 0.22]),
        "right_eye": np.array([x0 - 0.03, y0 - 0.08, h + 0.25]),
        "left_eye": np.array([x0 + 0.03, y0 - 0.08, h + 0.25]),
        "right_hip": np.array([x0 - 0.15, y0 + 0.02, h - 0.50]),
        "left_hip": np.array([x0 + 0.15, y0 + 0.02, h - 0.50]),
    }
    hanging = np.array([0.0, 0.08, -1.0]) / np.hypot(0.08, 1.0)
    for arm in ("right", "left"):
        shoulder = _shoulder(body, arm)
        joints[f"{arm}_shoulder"] = shoulder
        joints[f"{arm}_elbow"] = shoulder + body.upper_arm * hanging
        joints[f"{arm}_wrist"] = shoulder + (body.upper_arm + body.forearm) * hanging
    return joints


def pointing_arm(body: OperatorBody, arm: str, target: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The elbow and wrist (workplane frame, metres) of ``arm`` held straight from its shoulder
    towards ``target``: a board point (x, y) (z = 0), or a (3,) point."""
    shoulder = _shoulder(body, arm)
    t = np.asarray(target, dtype=np.float64)
    towards = (np.array((t[0], t[1], 0.0)) if t.shape == (2,) else t) - shoulder  # every frame of a gesture
    direction = towards / np.linalg.norm(towards)
    return shoulder + body.upper_arm * direction, shoulder + (body.upper_arm + body.forearm) * direction


def _shoulder(body: OperatorBody, arm: str) -> FloatArray:
    x, y = shoulder_xy(body, arm).tolist()
    return np.array((x, y, body.shoulder_height))


@dataclass(frozen=True)
class PointingError:
    """How far the operator's pointing is off the intended spot, on the board.

    The error is a bias field plus noise (the paper: "mostly bias, not noise"). For a target at
    horizontal distance d from the pointing shoulder, in the direction u (on the board):

    - along u: ``bias_m + overshoot * (d - reference_m)`` (far targets overshoot more, near
      ones less or even short);
    - across u: ``lateral_m`` towards the operator's right for the right hand, mirrored for
      the left (the hands' offsets mirror each other);
    - once per pointing gesture: a random offset of ``gesture_sd_m`` per axis (no two
      gestures at the same target land on the same spot); ``held_sd_m`` instead when the
      operator holds the arm on a marked target for long (the paper's P1, see :meth:`held`);
    - every frame: noise of ``noise_m`` per axis, moving the wrist on its ray, so the refinery
      sees noisy joints and its buffer averages them;
    - with ``ghost_rate`` per gesture, the pose estimator puts the resting arm's wrist on the
      pointing arm (the paper's ghost gestures when the arms overlap in the camera's view),
      so that the resting arm seems to point too (simulated cell only).
    """

    bias_m: float = 0.0
    overshoot: float = 0.0
    lateral_m: float = 0.0
    gesture_sd_m: float = 0.0
    noise_m: float = 0.0
    held_sd_m: float = 0.0
    reference_m: float = 0.6
    ghost_rate: float = 0.0

    @staticmethod
    def exact() -> PointingError:
        return PointingError()

    @staticmethod
    def paper(hand: str, dominant: str = "right") -> PointingError:
        """The model fitted to the paper's figures (``python -m app evaluate fit``)."""
        return PAPER_FIT["dominant" if hand == dominant else "other"]

    def bias(self, body: OperatorBody, arm: str, target_xy: tuple[float, float]) -> FloatArray:
        """The systematic offset (2,) on the board for this arm and target."""
        shoulder = shoulder_xy(body, arm)
        t = np.asarray(target_xy, dtype=np.float64)
        along = t - shoulder
        distance = float(np.linalg.norm(along))
        along = along / distance if distance > 1e-9 else np.array([0.0, -1.0])
        right_of_operator = np.array([along[1], -along[0]])  # the pointing direction turned clockwise
        if arm == "left":
            right_of_operator = -right_of_operator
        along_m = self.bias_m + self.overshoot * (distance - self.reference_m)
        offset: FloatArray = along_m * along + self.lateral_m * right_of_operator
        return offset

    def held(self) -> PointingError:
        """The same operator pointing carefully and long at a marked target (P1)."""
        return replace(self, gesture_sd_m=self.held_sd_m, ghost_rate=0.0)

    def gesture_offset(self, rng: np.random.Generator | None) -> FloatArray:
        """The random part of one gesture (2,), drawn when it starts."""
        if not self.gesture_sd_m or rng is None:
            return np.zeros(2)
        return rng.normal(0.0, self.gesture_sd_m, 2)

    def aim(
        self,
        body: OperatorBody,
        arm: str,
        target_xy: tuple[float, float],
        rng: np.random.Generator | None,
        gesture_offset: FloatArray | None = None,
    ) -> FloatArray:
        """The board point (3,) the arm actually points at, one frame: :meth:`centre` and
        this frame's noise."""
        return self.jitter(self.centre(body, arm, target_xy, gesture_offset), rng)

    def centre(self, body: OperatorBody, arm: str, target_xy: tuple[float, float],
               gesture_offset: FloatArray | None = None) -> FloatArray:  # fmt: skip
        """The board point (2,) one gesture at ``target_xy`` points at, before the frames'
        noise: the target, its bias, the gesture's offset."""
        p = np.asarray(target_xy, dtype=np.float64) + self.bias(body, arm, target_xy)
        return p + gesture_offset if gesture_offset is not None else p

    def jitter(self, centre: FloatArray, rng: np.random.Generator | None) -> FloatArray:
        """The board point (3,) pointed at one frame: ``centre`` (:meth:`centre`) and its noise."""
        p = centre + rng.normal(0.0, self.noise_m, 2) if self.noise_m and rng is not None else centre
        return np.array([p[0], p[1], 0.0])


# Fitted by `python -m app evaluate fit` (app/evaluation/fit.py, seed 0, two corrections by the
# pipeline) to the paper's P1, P2 and P3 figures.
PAPER_FIT = {
    "dominant": PointingError(
        bias_m=0.0153, overshoot=0.1026, lateral_m=-0.0235, gesture_sd_m=0.0227, noise_m=0.008, held_sd_m=0.0
    ),
    # ghost gestures: not fitted; the paper saw them when the non-dominant arm pointed
    "other": PointingError(
        bias_m=0.0577,
        overshoot=0.1743,
        lateral_m=-0.0299,
        gesture_sd_m=0.0048,
        noise_m=0.008,
        held_sd_m=0.0071,
        ghost_rate=0.5,
    ),
}


# -- a pointing error model in a file (python -m app evaluate fit --save FILE) ------------------------
ROLES = ("dominant", "other")  # the operator's dominant hand, and the other one


def load_pointing(path: str | Path, text: str | None = None) -> dict[str, PointingError]:
    """The models of a pointing file: ``dominant:`` and ``other:``, each with the fields of
    :class:`PointingError` (metres; ``overshoot`` per metre; ``ghost_rate`` per gesture).

    Raises:
        ConfigError: naming the file (line and column), the key and what was expected.
    """
    top = load_yaml(path, text)
    out = {role: _read_error(top.section(role)) for role in ROLES}
    top.done()
    return out


def _read_error(s: Section) -> PointingError:
    values = {}
    for f in fields(PointingError):
        default = getattr(PointingError, f.name)
        low, high = (-0.5, 0.5) if f.name in ("bias_m", "lateral_m", "overshoot") else (0.0, 2.0)
        if f.name == "ghost_rate":
            low, high = 0.0, 1.0
        values[f.name] = s.number(f.name, default, min=low, max=high)
    s.done()
    return PointingError(**values)


def save_pointing(path: str | Path, models: dict[str, PointingError], note: str = "") -> Path:
    """Writes ``models`` (``dominant``, ``other``) where :func:`load_pointing` reads them."""
    import yaml

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {role: {k: round(v, 5) for k, v in asdict(models[role]).items()} for role in ROLES}
    header = "# A simulated operator's pointing error (app/sim/operator.py, PointingError), per hand.\n"
    header += f"# {note}\n" if note else ""
    path.write_text(header + yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def pointing_for(spec: str, hand: str, dominant: str, base: Path | None = None) -> PointingError:
    """``exact``, ``paper`` (the fit to the paper), or a pointing file's model for ``hand``
    (relative to ``base``).

    Raises:
        ConfigError: the file is not a pointing file.
        FileNotFoundError: there is no such file.
    """
    if spec == "exact":
        return PointingError.exact()
    if spec == "paper":
        return PointingError.paper(hand, dominant)
    path = Path(spec) if base is None or Path(spec).is_absolute() else base / spec
    if not path.is_file():
        raise FileNotFoundError(f"{spec}: expected exact, paper or a pointing file (evaluate fit --save FILE)")
    return load_pointing(path)["dominant" if hand == dominant else "other"]
