"""What a snap server is asked for, what it answers, and what it says meanwhile."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from skills.snap.posterior import Belief

Vec3 = tuple[float, float, float]


class TargetType(Enum):
    OBJECT = "object"
    AREA = "area"


@dataclass(frozen=True)
class SnapGoal:
    """A request for a target.

    Attributes:
        target: an object or a place area.
        group: only objects of this class id (or of this group id's classes); None: any.
            The reference's ``group_id`` (-1: any).
        area: an area id already named (e.g. "place it in the left area").
        timeout_s: abort after this long; None: the server's default.
        among: only these object or area ids (the answer to "the left or the right one?"
            by a new gesture); the server then answers only when it is sure.
        outside_areas: objects lying in a place area are no candidates (a pick first, for a
            place: a gesture into an area then is for the place, not for what lies there).
    """

    target: TargetType
    group: str | None = None
    area: str | None = None
    timeout_s: float | None = None
    among: tuple[str, ...] | None = None
    outside_areas: bool = False


@dataclass(frozen=True)
class SnapResult:
    """A server's answer.

    Attributes:
        target_id: the object instance or area id; the class id when ``is_group``.
        target: object or area.
        class_id: the object's class (None for areas).
        p_workplane: the target's position in the workplane frame (the robot port converts
            it to its base frame).
        is_group: speech named a class with several instances: the caller narrows the
            gesture server to ``class_id`` (the paper's T2 flow).
        confidence: in [0, 1], comparable across strategies (speech naming one object: 1).
        strategy: the strategy that answered.
        samples: the gesture points (workplane x, y) the answer rests on.
        fallback: an area chosen as the nearest centre, the mean being outside every area.
        posterior: the candidates' probabilities, most probable first (a gesture's, by the
            ``posterior`` rule; speech naming one target: that target, 1).
        unsure: no candidate is clear: ``posterior``'s first ones are close and the cell must
            ask which is meant. Never a target to move to.
        reason: why it was decided: what was said, which arm, how many samples.
        arm: the arm whose gesture selected it (None: speech alone).
        gestured: that gesture's mean (workplane x, y, as calibrated, before anything the
            cell has learned): with the target, a label to learn from once it is confirmed.
    """

    target_id: str
    target: TargetType
    class_id: str | None
    p_workplane: Vec3
    is_group: bool
    confidence: float
    strategy: str
    samples: tuple[tuple[float, float], ...] = ()
    fallback: bool = False
    posterior: tuple[Belief, ...] = ()
    unsure: bool = False
    reason: str = ""
    arm: str | None = None
    gestured: tuple[float, float] | None = None


@dataclass(frozen=True)
class SnapFailure:
    """Why a strategy gave up, in words the cell can say ("I see no big bolt")."""

    reason: str


@dataclass(frozen=True)
class SnapFeedback:
    """Progress of a selection: a short text, samples collected of those needed, their spread."""

    text: str
    samples: int = 0
    needed: int = 0
    spread_m: float | None = None
