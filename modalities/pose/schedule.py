"""Which tracked people get a landmark pass on a frame: the operator on every frame, everyone
else on every ``bystander_every``-th (``perception.bystander_every``).

The landmark model costs the same for each person it runs on; what must be fresh on every
frame is the operator's arms (their gestures select targets). A bystander is still tracked
(their region kept, their id with it) and still seen often enough for the operator policy to
notice them stepping into the zone. Those frames are spread over people by their track id,
so that two bystanders do not both run on one frame. A person just found runs at once.

The pose estimator asks :meth:`RoleSchedule.due` per person; the perception pipeline tells
it the operator (:meth:`RoleSchedule.focus`) after each frame's policy; the simulated cell
keeps the same schedule for the people it shows."""

from __future__ import annotations


class RoleSchedule:
    def __init__(self, bystander_every: int = 1) -> None:
        if bystander_every < 1:
            raise ValueError(f"bystander_every must be at least 1, got {bystander_every}")
        self.bystander_every = bystander_every
        self.operator: int | None = None
        self.frame = 0

    def due(self, person_id: int) -> bool:
        """Whether ``person_id``'s landmarks are taken on this frame."""
        n = self.bystander_every
        return n == 1 or person_id == self.operator or (self.frame + person_id) % n == 0

    def focus(self, operator: int | None) -> None:
        """The operator the policy chose on the last frame (None: nobody yet)."""
        self.operator = operator

    def next_frame(self) -> None:
        self.frame += 1
