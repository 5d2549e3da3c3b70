"""Who the operator is: the one tracked person whose gestures may select targets.

Bystanders are seen by the camera too; their gestures never reach the snap servers. The
refinery tracks people (:class:`~modalities.refinery.PersonFrame`, with where each stands on
the board's plane); an :class:`OperatorPolicy` chooses one of them, frame by frame.

Policies (``operator.policy`` in the cell file):

- ``nearest``: the tracked person standing nearest the cell's operator position, if within
  ``zone_radius`` of it;
- ``last_pointing``: of the people inside the zone, the one who pointed at the board last
  (within ``FORGET_POINTING_S``; the nearest one until somebody points).

A person not seen in a frame stays the operator for ``hold_s`` (a missed detection is not a
change of operator); after that nobody is, until someone stands in the zone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from modalities.refinery import PersonFrame
from modalities.schema import Section

POLICIES = ("nearest", "last_pointing")
FORGET_POINTING_S = 30.0  # last_pointing: who pointed longer ago than this no longer counts


@dataclass(frozen=True)
class OperatorPolicyParams:
    """Attributes:
    position: where the operator stands, workplane frame (x, y), metres.
    zone_radius_m: only a person standing this close to ``position`` can be the operator.
    policy: ``nearest`` or ``last_pointing``.
    hold_s: a chosen operator not seen stays chosen this long, seconds.
    """

    position: tuple[float, float]
    zone_radius_m: float = 0.5
    policy: str = "nearest"
    hold_s: float = 1.0

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ValueError(f"operator policy must be one of {', '.join(POLICIES)}, got {self.policy!r}")
        if not self.zone_radius_m > 0:
            raise ValueError(f"zone_radius must be positive, got {self.zone_radius_m}")

    @staticmethod
    def read(s: Section, position: tuple[float, float]) -> OperatorPolicyParams:
        """The policy's keys of the cell file's ``operator:`` section (which also holds the
        simulated operator's body)."""
        return OperatorPolicyParams(
            position,
            s.number("zone_radius", 0.5, min=0.0, exclusive_min=True),
            s.text("policy", "nearest", choices=POLICIES),
            s.number("hold", 1.0, min=0.0),
        )


class OperatorPolicy:
    """Chooses the operator's person track among the people of each frame."""

    def __init__(self, params: OperatorPolicyParams) -> None:
        self.params = params
        self.operator: int | None = None
        self._seen_at = -math.inf
        self._pointed_at: dict[int, float] = {}

    def choose(self, stamp: float, people: Sequence[PersonFrame]) -> int | None:
        """The operator's person id after the frame at ``stamp`` with ``people``, or None."""
        p = self.params
        forget = stamp - FORGET_POINTING_S  # tracks come and go for hours: the memory stays small
        self._pointed_at = {pid: t for pid, t in self._pointed_at.items() if t >= forget}
        in_zone: list[tuple[float, PersonFrame]] = []
        for person in people:
            if person.points:
                self._pointed_at[person.person_id] = stamp
            if person.xy_workplane is not None:
                d = math.dist(person.xy_workplane, p.position)
                if d <= p.zone_radius_m:
                    in_zone.append((d, person))
        chosen: int | None = None
        if in_zone:
            in_zone.sort(key=lambda dp: (dp[0], dp[1].person_id))
            chosen = in_zone[0][1].person_id
            if p.policy == "last_pointing":
                pointed = [(self._pointed_at[q.person_id], q.person_id) for _, q in in_zone
                           if q.person_id in self._pointed_at]  # fmt: skip
                if pointed:
                    chosen = max(pointed)[1]
        if chosen is not None:
            self.operator, self._seen_at = chosen, stamp
        elif stamp - self._seen_at > p.hold_s:
            self.operator = None
        return self.operator
