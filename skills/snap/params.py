"""``snap:`` in the cell file: the snap-to-target strategies and their dispatch (this layer's
settings, read and validated here)."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType

from modalities.pointing_calibration import PointingModel
from modalities.schema import Section

SNAP_STRATEGIES = {"object": ("gesture_object", "speech_object"), "area": ("gesture_area", "speech_area")}
SNAP_POLICIES = ("first_valid", "best_within_window")
SNAP_RULES = ("posterior", "nearest")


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

    samples: int = 15
    radius_m: float = 0.05
    max_object_distance_m: float = 0.10
    arm: str = "both"
    timeout_s: float = 20.0
    policy: str = "first_valid"
    window_s: float = 0.5
    servers: MappingProxyType[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType(SNAP_STRATEGIES))
    rule: str = "posterior"
    threshold: float = 0.99
    min_samples: int = 5
    pointing: PointingModel = field(default_factory=PointingModel)
    other_arm_pointing: PointingModel = field(default_factory=PointingModel)
    learn: bool = True

    @staticmethod
    def from_section(s: Section) -> SnapParams:
        """Raises: ConfigError naming the file and the key."""
        servers_section = s.section("servers", {})
        servers = {}
        for target, known in SNAP_STRATEGIES.items():
            names = tuple(servers_section.texts(target, list(known)))
            for name in names:
                if name not in known:
                    raise servers_section.error(target, f"strategies among {', '.join(known)}", name)
            if not names or len(set(names)) != len(names):
                raise servers_section.error(target, "at least one strategy, none twice", list(names))
            servers[target] = names
        servers_section.done()
        spread = s.section("uncalibrated", {})
        sample_sd = spread.number("sample_sd", PointingModel.sample_sd_m, min=0.0, max=0.5, exclusive_min=True)
        gesture_sd = spread.number("gesture_sd", PointingModel.gesture_sd_m, min=0.0, max=0.5, exclusive_min=True)
        pointing = PointingModel(gesture_sd, sample_sd)
        other_arm = PointingModel(spread.number("other_arm_gesture_sd", gesture_sd, min=0.0, max=0.5,
                                                exclusive_min=True), sample_sd)  # fmt: skip
        spread.done()
        samples = s.integer("samples", 15, min=1, max=1000)
        params = SnapParams(
            samples,
            s.number("radius", 0.05, min=0.0, max=0.5, exclusive_min=True),  # a gesture's spread on a table
            s.number("max_object_distance", 0.10, min=0.0, max=1.0, exclusive_min=True),
            s.text("arm", "both", choices=("right", "left", "both")),
            s.number("timeout", 20.0, min=0.0, max=600.0, exclusive_min=True),  # ten minutes at most
            s.text("policy", "first_valid", choices=SNAP_POLICIES),
            s.number("window", 0.5, min=0.0, max=10.0),
            MappingProxyType(servers),
            s.text("rule", "posterior", choices=SNAP_RULES),
            s.number("threshold", 0.99, min=0.5, max=1.0, exclusive_min=True),
            s.integer("min_samples", min(5, samples), min=1, max=samples),
            pointing,
            other_arm,
            s.boolean("learn", True),
        )
        s.done()
        return params
