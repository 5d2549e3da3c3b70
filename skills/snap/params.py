"""``snap:`` in the cell file: the snap-to-target strategies and their dispatch (this layer's
settings, read and validated here)."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType

from modalities.pointing_calibration import PointingModel
from modalities.schema import Section
from modalities.settings import REQUIRED, Choice, Flag, Integer, Keys, Nested, Number, Texts

SNAP_STRATEGIES = {"object": ("gesture_object", "speech_object"), "area": ("gesture_area", "speech_area")}
SNAP_POLICIES = ("first_valid", "best_within_window")
SNAP_RULES = ("posterior", "nearest")

SNAP = Keys(
    "snap", "Snap-to-target: how a gesture or a word selects an object or a place area.",
    Integer("samples", 15, "gesture points averaged for a selection (the paper: N = 15)", min=1, max=1000),
    Number("radius", 0.05, "every sample this close to their mean (the paper: 5 cm)", "m", min=0.0, max=0.5,
           exclusive_min=True),
    Number("max_object_distance", 0.10, "the nearest object this close to the mean", "m", min=0.0, max=1.0,
           exclusive_min=True),
    Choice("arm", "both", "which arm selects (`both`: either)", choices=("right", "left", "both")),
    Number("timeout", 20.0, "a selection not made by then is aborted", "s", min=0.0, max=600.0,
           exclusive_min=True),
    Choice("policy", "first_valid", "`first_valid`: the first valid answer wins; `best_within_window`: answers "
           "within `window` of the first compete on confidence", choices=SNAP_POLICIES),
    Number("window", 0.5, "how long answers compete (`best_within_window`)", "s", min=0.0, max=10.0),
    Nested("servers", {}, "per target type, the strategies asked in parallel (see `snap.servers`)"),
    Choice("rule", "posterior", "`posterior`: a candidate's posterior reaches `threshold`; `nearest`: the "
           "paper's nearest object to the mean of `samples`", choices=SNAP_RULES),
    Number("threshold", 0.99, "the posterior a selection needs (`posterior`)", min=0.5, max=1.0,
           exclusive_min=True),
    Integer("min_samples", 5, "gesture points before a posterior may select (at most `samples`)", min=1,
            shown="5, or `samples` if fewer"),
    Nested("uncalibrated", {}, "an operator's spread when no calibration says it (see `snap.uncalibrated`)"),
    Flag("learn", True, "learn the operator's pointing offset and spread from the selections they let finish"),
)  # fmt: skip
SERVERS = Keys(
    "snap.servers", "The strategies asked in parallel for each target type.",
    Texts("object", SNAP_STRATEGIES["object"], "among " + ", ".join(f"`{n}`" for n in SNAP_STRATEGIES["object"])),
    Texts("area", SNAP_STRATEGIES["area"], "among " + ", ".join(f"`{n}`" for n in SNAP_STRATEGIES["area"])),
)  # fmt: skip
UNCALIBRATED = Keys(
    "snap.uncalibrated", "An operator's pointing spread, metres per axis, when no calibration says it.",
    Number("gesture_sd", PointingModel.gesture_sd_m, "the gesture mean's spread with the dominant arm "
           "(`operator.handedness`)", "m", min=0.0, max=0.5, exclusive_min=True),
    Number("other_arm_gesture_sd", REQUIRED, "... with the other arm", "m", min=0.0, max=0.5, exclusive_min=True,
           shown="`gesture_sd`"),
    Number("sample_sd", PointingModel.sample_sd_m, "one gesture sample's spread about its mean", "m", min=0.0,
           max=0.5, exclusive_min=True),
)  # fmt: skip


@dataclass(frozen=True)
class SnapParams:
    """Attributes:
    samples: gesture points averaged for a selection (the paper: N = 15).
    radius_m: every sample must lie this close to their mean (the paper: 5 cm).
    max_object_distance_m: the nearest object must be this close to the mean.
    arm: ``right``, ``left`` or ``both`` (either arm may select).
    timeout_s: a selection not made by then is aborted.
    policy: ``first_valid`` (the first valid answer wins) or ``best_within_window``
        (answers within ``window_s`` of the first compete on confidence).
    servers: per target type (``object``, ``area``), the strategies asked in parallel.
    rule: how a gesture selects: ``posterior`` (a candidate's posterior reaches
        ``threshold``, from ``min_samples`` samples on; two candidates left close after
        ``samples``: the cell asks which) or ``nearest`` (the paper's: the mean of ``samples``
        stable samples, the nearest object or the area containing it).
    threshold: the posterior a selection needs (``posterior``).
    min_samples: gesture points before a posterior may select (``posterior``).
    pointing: an operator's spread with their dominant arm (``operator.handedness``) when
        no calibration says it (``uncalibrated:`` in the file).
    other_arm_pointing: ... with the other arm (about twice as wide, the paper found).
    """

    samples: int = SNAP.default("samples")
    radius_m: float = SNAP.default("radius")
    max_object_distance_m: float = SNAP.default("max_object_distance")
    arm: str = SNAP.default("arm")
    timeout_s: float = SNAP.default("timeout")
    policy: str = SNAP.default("policy")
    window_s: float = SNAP.default("window")
    servers: MappingProxyType[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType(SNAP_STRATEGIES))
    rule: str = SNAP.default("rule")
    threshold: float = SNAP.default("threshold")
    min_samples: int = SNAP.default("min_samples")
    pointing: PointingModel = field(default_factory=PointingModel)
    other_arm_pointing: PointingModel = field(default_factory=PointingModel)
    learn: bool = SNAP.default("learn")

    @staticmethod
    def from_section(s: Section) -> SnapParams:
        """Raises: ConfigError naming the file and the key."""
        s.known(*SNAP.names())
        servers_section = SNAP.read(s, "servers")
        servers_section.known(*SERVERS.names())
        servers = {}
        for target, known in SNAP_STRATEGIES.items():
            names = tuple(SERVERS.read(servers_section, target))
            for name in names:
                if name not in known:
                    raise servers_section.error(target, f"strategies among {', '.join(known)}", name)
            if not names or len(set(names)) != len(names):
                raise servers_section.error(target, "at least one strategy, none twice", list(names))
            servers[target] = names
        spread = SNAP.read(s, "uncalibrated")
        spread.known(*UNCALIBRATED.names())
        sample_sd = UNCALIBRATED.read(spread, "sample_sd")
        gesture_sd = UNCALIBRATED.read(spread, "gesture_sd")
        other_arm = PointingModel(UNCALIBRATED.read(spread, "other_arm_gesture_sd", gesture_sd), sample_sd)
        samples = SNAP.read(s, "samples")
        return SnapParams(
            samples,
            SNAP.read(s, "radius"),
            SNAP.read(s, "max_object_distance"),
            SNAP.read(s, "arm"),
            SNAP.read(s, "timeout"),
            SNAP.read(s, "policy"),
            SNAP.read(s, "window"),
            MappingProxyType(servers),
            SNAP.read(s, "rule"),
            SNAP.read(s, "threshold"),
            SNAP.read(s, "min_samples", min(SNAP.default("min_samples"), samples), max=samples),
            PointingModel(gesture_sd, sample_sd),
            other_arm,
            SNAP.read(s, "learn"),
        )
