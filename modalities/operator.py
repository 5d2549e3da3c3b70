"""Who the operator is: the one tracked person whose gestures may select targets.

Bystanders are seen by the camera too; their gestures never reach the snap servers. The
refinery tracks people (:class:`~modalities.refinery.PersonFrame`, with where each stands on
the board's plane); an :class:`OperatorPolicy` chooses one of them, frame by frame.

Policy (``operator.policy`` in the cell file): ``nearest``, the tracked person standing
nearest the cell's operator position, if within ``zone_radius`` of it. (``last_pointing``,
the one of the zone who pointed last, is gone: a bystander standing in the zone who pointed
after the operator took the selection over without any act of the operator's.)

A person not seen in a frame stays the operator for ``hold_s`` (a missed detection is not a
change of operator); after that nobody is, until someone stands in the zone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from modalities.refinery import PersonFrame
from modalities.schema import Section
from modalities.settings import Choice, Keys, Number

POLICIES = ("nearest",)
REMOVED = {"last_pointing": "a bystander in the zone who pointed last would take the selection over"}
POLICY_KEYS = (  # in the cell file's `operator:` section, beside the simulated operator's body
    Number("zone_radius", 0.5, "only someone standing this close to `position` can be the operator", "m",
           min=0.0, max=3.0, exclusive_min=True),
    Choice("policy", "nearest", "of the people in the zone, the one standing nearest `position` "
           "(`last_pointing` is refused: a bystander could take the selection over)", choices=POLICIES),
    Number("hold", 1.0, "an operator not seen stays chosen this long", "s", min=0.0, max=60.0),
)  # fmt: skip
_POLICY = Keys.unregistered(*POLICY_KEYS)  # read here; listed in the reference under `operator`


@dataclass(frozen=True)
class OperatorPolicyParams:
    """Attributes:
    position: where the operator stands, workplane frame (x, y), metres.
    zone_radius_m: only a person standing this close to ``position`` can be the operator.
    policy: ``nearest``.
    hold_s: a chosen operator not seen stays chosen this long, seconds.
    """

    position: tuple[float, float]
    zone_radius_m: float = _POLICY.default("zone_radius")
    policy: str = _POLICY.default("policy")
    hold_s: float = _POLICY.default("hold")

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            why = f" ({self.policy} is gone: {REMOVED[self.policy]})" if self.policy in REMOVED else ""
            raise ValueError(f"operator policy must be one of {', '.join(POLICIES)}{why}, got {self.policy!r}")
        if not self.zone_radius_m > 0:
            raise ValueError(f"zone_radius must be positive, got {self.zone_radius_m}")

    @staticmethod
    def read(s: Section, position: tuple[float, float]) -> OperatorPolicyParams:
        """The policy's keys of the cell file's ``operator:`` section (which also holds the
        simulated operator's body)."""
        policy = s.raw("policy", _POLICY.default("policy"))
        if isinstance(policy, str) and policy in REMOVED:  # (not a string: the Choice key says what is expected)
            raise s.error("policy", f"nearest ({policy} is gone: {REMOVED[policy]})", policy)
        zone, chosen, hold = (_POLICY.read(s, k) for k in ("zone_radius", "policy", "hold"))
        return OperatorPolicyParams(position, zone, chosen, hold)


class OperatorPolicy:
    """Chooses the operator's person track among the people of each frame."""

    def __init__(self, params: OperatorPolicyParams) -> None:
        self.params = params
        self.operator: int | None = None
        self._seen_at = -math.inf

    def choose(self, stamp: float, people: Sequence[PersonFrame]) -> int | None:
        """The operator's person id after the frame at ``stamp`` with ``people``, or None."""
        p = self.params
        in_zone: list[tuple[float, PersonFrame]] = []
        for person in people:
            if person.xy_workplane is not None:
                d = math.dist(person.xy_workplane, p.position)
                if d <= p.zone_radius_m:
                    in_zone.append((d, person))
        chosen: int | None = None
        if in_zone:
            in_zone.sort(key=lambda dp: (dp[0], dp[1].person_id))
            chosen = in_zone[0][1].person_id
        if chosen is not None:
            self.operator, self._seen_at = chosen, stamp
        elif stamp - self._seen_at > p.hold_s:
            self.operator = None
        return self.operator
