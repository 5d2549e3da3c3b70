"""Per-operator pointing calibration: how one person's gestures miss, per arm, and the
correction that takes it out.

The paper's operators missed by a constant-looking bias per hand (3.0-3.3 cm right, 6.4-6.7 cm
left), far targets overshooting. Pointing at known spots (the board's corner markers, printed
targets) measures it: for each spot and arm, the means of a few held gestures. A correction
maps a gestured point (workplane x, y) to the spot meant. Three models are fitted and the one
with the least leave-one-spot-out error is kept:

- ``none``: the gestured point as it is;
- ``offset``: a constant shift (2 parameters);
- ``affine``: a linear map and a shift (6 parameters): an overshoot growing with the distance
  from the operator is a scaling about where they stand, which this holds.

What is left after the correction is the operator's :class:`PointingModel` for that arm: the
spread of one gesture's mean about the spot meant (``gesture_sd_m``) and of single gesture
points about their gesture's mean (``sample_sd_m``). A selection's posterior reads it
(:mod:`skills.snap.posterior`).

The operator file is YAML, meant to be read and edited::

    name: alice
    arms:
      right:
        model: affine
        matrix: [[1.02, 0.01], [0.0, 0.97]]   # corrected = matrix @ gestured + offset
        offset: [-0.01, 0.02]                 # metres
        gesture_sd: 0.021                     # metres, per axis
        sample_sd: 0.004
        spots: [{at: [0.1, 0.1], residual_cm: 0.8}, ...]   # for the reader; not used
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from modalities.schema import Section, load_yaml

XY = tuple[float, float]
MODELS = ("none", "offset", "affine")
# Where the operator points during a calibration (workplane x, y, metres; a 3 x 3 grid of
# printed targets 10-15 cm inside the edges of the 80 x 60 cm board, away from P1's targets).
SPOTS: tuple[XY, ...] = tuple((x, y) for y in (0.10, 0.30, 0.50) for x in (0.15, 0.40, 0.65))
HELD_PER_SPOT = 2  # careful gestures, held on the printed target: they fit the correction
QUICK_PER_SPOT = 2  # gestures as at work: what is left of their error is the operator's spread
ARMS = ("right", "left")


@dataclass(frozen=True)
class PointingModel:
    """How far an operator's gestures fall from the spot meant, per axis, in metres.

    Attributes:
        gesture_sd_m: of one gesture's mean about the spot meant (what holding the arm longer
            does not average away).
        sample_sd_m: of single gesture points about their gesture's mean.
    """

    gesture_sd_m: float = 0.04
    sample_sd_m: float = 0.01

    def __post_init__(self) -> None:
        for name in ("gesture_sd_m", "sample_sd_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number of metres, got {value!r}")

    def sd_m(self, samples: int) -> float:
        """The spread (per axis) of the mean of ``samples`` consecutive gesture points about
        the spot meant. Consecutive points are running means of the refinery's buffer and
        share most hits: they count as ``samples / 5`` independent ones (at least one)."""
        independent = max(1.0, samples / 5.0)
        return math.sqrt(self.gesture_sd_m**2 + self.sample_sd_m**2 / independent)


@dataclass(frozen=True)
class SpotResidual:
    at: XY
    residual_cm: float  # after the correction, fitted without this spot


@dataclass(frozen=True)
class ArmCorrection:
    """One arm's correction, ``corrected = matrix @ gestured + offset`` (workplane, metres),
    and what is left of its error (:class:`PointingModel`)."""

    model: str
    matrix: tuple[XY, XY]
    offset: XY
    pointing: PointingModel
    spots: tuple[SpotResidual, ...] = ()

    def correct(self, xy: XY) -> XY:
        (a, b), (c, d) = self.matrix
        return a * xy[0] + b * xy[1] + self.offset[0], c * xy[0] + d * xy[1] + self.offset[1]

    @property
    def residual_cm(self) -> float:
        """Mean leave-one-spot-out error after the correction."""
        return float(np.mean([s.residual_cm for s in self.spots])) if self.spots else math.nan


@dataclass(frozen=True)
class OperatorCalibration:
    """An operator's corrections, per arm (an arm not calibrated is used as it is)."""

    name: str
    arms: Mapping[str, ArmCorrection]
    source: str = ""

    def correct(self, arm: str, xy: XY) -> XY:
        correction = self.arms.get(arm)
        return xy if correction is None else correction.correct(xy)

    def pointing(self, arm: str) -> PointingModel | None:
        correction = self.arms.get(arm)
        return None if correction is None else correction.pointing

    # -- the file --------------------------------------------------------------------------
    @staticmethod
    def load(path: str | Path, text: str | None = None) -> OperatorCalibration:
        """Raises: ConfigError naming the file (line and column) and the key."""
        top = load_yaml(path, text)
        name = top.text("name")
        arms_section = top.section("arms")
        arms = {}
        for arm, _ in arms_section.items():
            if arm not in ARMS:
                raise arms_section.error(arm, "an arm: right or left", arm)
            arms[arm] = _read_arm(arms_section.section(arm))
        if not arms:
            raise top.error("arms", "at least one arm (right, left)", {})
        arms_section.done()
        top.done()
        return OperatorCalibration(name, arms, top.source)

    def save(self, path: str | Path, made_by: str = "python -m app calibrate operator") -> Path:
        """Writes the operator file (``made_by``: what made it, in its header)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        data: dict[str, Any] = {"name": self.name, "arms": {}}
        for arm, c in self.arms.items():
            data["arms"][arm] = {
                "model": c.model,
                "matrix": [[round(v, 5) for v in row] for row in c.matrix],
                "offset": [round(v, 5) for v in c.offset],
                "gesture_sd": round(c.pointing.gesture_sd_m, 5),
                "sample_sd": round(c.pointing.sample_sd_m, 5),
                "spots": [{"at": [round(v, 4) for v in s.at], "residual_cm": round(s.residual_cm, 2)} for s in c.spots],
            }
        header = (f"# Pointing calibration of {self.name} ({made_by}).\n"
                  "# corrected = matrix @ gestured + offset (workplane x, y, metres); gesture_sd, sample_sd: what is\n"
                  "# left of the error, per axis (metres); spots: each spot's error after the correction, fitted\n"
                  "# without that spot.\n")  # fmt: skip
        path.write_text(header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None), encoding="utf-8")
        return path


def _read_arm(s: Section) -> ArmCorrection:
    model = s.text("model", "affine", choices=MODELS)
    rows = s.raw("matrix", [[1.0, 0.0], [0.0, 1.0]])
    if not (isinstance(rows, list) and len(rows) == 2 and all(isinstance(r, list) and len(r) == 2 for r in rows)
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                    for r in rows for v in r)):  # fmt: skip
        raise s.error("matrix", "two rows of two numbers, [[a, b], [c, d]]", rows)
    (a, b), (c, d) = rows
    if abs(a * d - b * c) < 0.2:
        raise s.error("matrix", "a map that keeps the board's shape (determinant near 1)", rows)
    ox, oy = s.numbers("offset", 2, [0.0, 0.0])
    if max(abs(ox), abs(oy)) > 0.5:
        raise s.error("offset", "a shift within 0.5 m", [ox, oy])
    pointing = PointingModel(
        s.number("gesture_sd", min=0.0, max=0.5, exclusive_min=True),
        s.number("sample_sd", min=0.0, max=0.5, exclusive_min=True),
    )
    spots = []
    for spot in s.sections("spots", []):
        x, y = spot.numbers("at", 2)
        spots.append(SpotResidual((x, y), spot.number("residual_cm", min=0.0)))
        spot.done()
    s.done()
    return ArmCorrection(model, ((float(a), float(b)), (float(c), float(d))), (ox, oy), pointing, tuple(spots))


# -- fitting ---------------------------------------------------------------------------------
@dataclass
class ArmGestures:
    """What one arm's calibration collected: per spot (workplane x, y), the means of its
    careful, held gestures and of its quick ones (as at work), and the spread of single
    points about their gesture's mean (metres, per axis)."""

    spots: list[XY] = field(default_factory=list)
    means: list[list[XY]] = field(default_factory=list)
    quick: list[list[XY]] = field(default_factory=list)
    point_sd_m: list[float] = field(default_factory=list)

    def add(self, spot: XY, mean: XY, point_sd_m: float, held: bool = True) -> None:
        if spot not in self.spots:
            self.spots.append(spot)
            self.means.append([])
            self.quick.append([])
        (self.means if held else self.quick)[self.spots.index(spot)].append(mean)
        self.point_sd_m.append(point_sd_m)


def _fit(model: str, measured: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(matrix, offset) of ``model`` mapping measured (n, 2) onto truth (n, 2), least squares."""
    if model == "none" or len(measured) == 0:
        return np.eye(2), np.zeros(2)
    if model == "offset":
        return np.eye(2), (truth - measured).mean(axis=0)
    design = np.hstack([measured, np.ones((len(measured), 1))])
    solution, *_ = np.linalg.lstsq(design, truth, rcond=None)
    return solution[:2].T, solution[2]


def fit_arm(gestures: ArmGestures) -> ArmCorrection:
    """The model with the least leave-one-spot-out error on the held gestures (an affine
    map needs 4 spots), its parameters fitted on every spot, and what is left of the error:
    of the quick gestures after the correction when there are any, else of the held ones.

    Raises:
        ValueError: fewer than 3 spots, or a spot without a held gesture.
    """
    if len(gestures.spots) < 3 or any(not m for m in gestures.means):
        raise ValueError(f"a calibration needs held gestures at 3 spots or more, got {len(gestures.spots)}")
    truth = np.array([s for s, ms in zip(gestures.spots, gestures.means, strict=True) for _ in ms])
    measured = np.array([m for ms in gestures.means for m in ms])
    spot_of = np.array([k for k, ms in enumerate(gestures.means) for _ in ms])
    scores: dict[str, tuple[float, list[float]]] = {}
    for model in MODELS:
        if model == "affine" and len(gestures.spots) < 4:
            continue
        per_spot = []
        for k in range(len(gestures.spots)):
            keep = spot_of != k
            matrix, offset = _fit(model, measured[keep], truth[keep])
            corrected = measured[~keep] @ matrix.T + offset
            per_spot.append(float(np.linalg.norm(corrected - truth[~keep], axis=1).mean()))
        scores[model] = (float(np.mean(per_spot)), per_spot)
    best = min(scores, key=lambda m: float(scores[m][0]))
    matrix, offset = _fit(best, measured, truth)
    corrected = measured @ matrix.T + offset
    # what is left, per axis: the fitted residuals' spread, or the left-out ones' (the mean
    # norm of a 2-D normal is sd * sqrt(pi / 2)), whichever is larger: never below 2 mm
    fitted_sd = float(np.sqrt(np.mean((corrected - truth) ** 2)))
    gesture_sd = max(fitted_sd, float(scores[best][0]) / math.sqrt(math.pi / 2), 0.002)
    quick = [(s, m) for s, ms in zip(gestures.spots, gestures.quick, strict=True) for m in ms]
    if len(quick) >= 2:  # the spread as at work: the quick gestures' error after the correction
        q_truth, q_measured = np.array([s for s, _ in quick]), np.array([m for _, m in quick])
        q_corrected = q_measured @ matrix.T + offset
        gesture_sd = max(float(np.sqrt(np.mean((q_corrected - q_truth) ** 2))), gesture_sd)
    sample_sd = max(float(np.mean(gestures.point_sd_m)), 0.001)
    spots = tuple(SpotResidual(s, r * 100) for s, r in zip(gestures.spots, scores[best][1], strict=True))
    (a, b), (c, d) = matrix.tolist()
    return ArmCorrection(best, ((a, b), (c, d)), (float(offset[0]), float(offset[1])),
                         PointingModel(gesture_sd, sample_sd), spots)  # fmt: skip


def fit_operator(name: str, collected: Mapping[str, ArmGestures]) -> OperatorCalibration:
    return OperatorCalibration(name, {arm: fit_arm(g) for arm, g in collected.items()})


def read_calibration(s: Section, key: str = "calibration") -> OperatorCalibration | None:
    """The operator file named by ``key`` of ``s`` (relative to ``s``'s file), or None.

    Raises:
        ConfigError: naming ``s``'s file and key when the file cannot be read, else the
            operator file's own (its line and column).
    """
    name = s.raw(key, None)
    if name is None:
        return None
    if not isinstance(name, str) or not name.strip():
        raise s.error(key, "the path of an operator file (python -m app calibrate operator)", name)
    path = Path(name)
    if not path.is_absolute():
        path = Path(s.source).parent / path
    if not path.is_file():
        raise s.error(key, "an operator file that exists (python -m app calibrate operator)", str(path))
    return OperatorCalibration.load(path)
