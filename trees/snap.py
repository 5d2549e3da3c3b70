"""Asking the snap servers in parallel, and taking the first valid answer.

Blackboard keys (all under ``/snap/``):

=============  =====  ===============================================================
key            who    meaning
=============  =====  ===============================================================
target         read   the :class:`~skills.snap.goal.TargetType` asked for (set by the flow)
group          r/w    a class or group id restricting objects; the composite writes it
                      when speech names a class with several instances (the paper's T2)
area           read   an area id named with the command, or None
among          read   only these ids (a question's follow-up by gesture), or None
outside_areas  read   no object lying in a place area (a pick first, for a place), or None
result         write  the winning :class:`~skills.snap.goal.SnapResult` (None until then)
server         write  the name of the server that gave it
failure        write  why every server failed (a sentence the cell can say), or None
=============  =====  ===============================================================

py_trees' own ``Parallel`` with ``SuccessOnOne`` returns FAILURE as soon as any child fails:
with a speech server that gives up ("I see no big bolt") or times out while the gesture server
is still collecting, the whole selection would fail. :class:`FirstValidAnswer` is a
``Parallel`` (so py_trees' display draws it as one, with its children) whose tick stops
ticking a child once it has finished and fails only when every child has failed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import py_trees
from py_trees.common import Access, Status

from skills.clock import Clock
from skills.snap.goal import SnapFailure, SnapGoal, SnapResult, TargetType
from skills.snap.server import SnapServerPort, SnapStatus
from trees.errors import TreeSetupError
from trees.keys import (
    SNAP_AMONG,
    SNAP_AREA,
    SNAP_FAILURE,
    SNAP_GROUP,
    SNAP_OUTSIDE_AREAS,
    SNAP_RESULT,
    SNAP_SERVER,
    SNAP_TARGET,
)

KEYS = (SNAP_TARGET, SNAP_GROUP, SNAP_AREA, SNAP_RESULT, SNAP_SERVER, SNAP_FAILURE, SNAP_AMONG, SNAP_OUTSIDE_AREAS)


def snap_blackboard(name: str) -> py_trees.blackboard.Client:
    """A client with write access to every ``/snap/`` key, all initialised."""
    client = py_trees.blackboard.Client(name=name)
    for key in KEYS:
        client.register_key(key=key, access=Access.WRITE)
    client.set(SNAP_TARGET, TargetType.OBJECT)
    for key in KEYS[1:]:
        client.set(key, None)
    return client


class RequestSnap(py_trees.behaviour.Behaviour):
    """Sends a goal to one snap server on ``initialise`` and polls it on every ``update``.

    Blackboard: reads ``/snap/target``, ``/snap/group``, ``/snap/area``, ``/snap/among``,
    ``/snap/outside_areas``.

    SUCCESS: the server answered (see :attr:`result`). FAILURE: it aborted (see
    :attr:`failure`; the reason is the feedback message). RUNNING: it is still collecting;
    the feedback message is the server's. Interrupted (``terminate(INVALID)``), it cancels
    the server's goal.

    Args:
        server: the server's name among the ``snap_servers`` given to ``setup``.
        follow_group: re-send the goal when ``/snap/group`` changes (the gesture servers in
            the T2 flow).
    """

    def __init__(self, server: str, *, follow_group: bool = False, name: str | None = None) -> None:
        super().__init__(name=name or f"Ask {server}")
        self.server_name = server
        self.follow_group = follow_group
        self.server: SnapServerPort | None = None
        self.result: SnapResult | None = None
        self.failure: SnapFailure | None = None
        self._group: str | None = None
        self.blackboard = self.attach_blackboard_client(name=self.name)
        for key in (SNAP_TARGET, SNAP_GROUP, SNAP_AREA, SNAP_AMONG, SNAP_OUTSIDE_AREAS):
            self.blackboard.register_key(key=key, access=Access.READ)

    def setup(self, **kwargs: Any) -> None:
        servers: Mapping[str, SnapServerPort] | None = kwargs.get("snap_servers")
        if servers is None or self.server_name not in servers:
            known = ", ".join(servers) if servers else "none"
            raise TreeSetupError(f"{self.name}: no snap server '{self.server_name}' (servers given: {known})")
        self.server = servers[self.server_name]

    def initialise(self) -> None:
        self.result = None
        self.failure = None
        self._send()

    def _send(self) -> None:
        assert self.server is not None, f"{self.name}: setup() was not called"
        self._group = self.blackboard.get(SNAP_GROUP)
        bb = self.blackboard
        goal = SnapGoal(bb.get(SNAP_TARGET), self._group, bb.get(SNAP_AREA), among=bb.get(SNAP_AMONG),
                        outside_areas=bool(bb.get(SNAP_OUTSIDE_AREAS)))  # fmt: skip
        self.server.send(goal)

    def update(self) -> Status:
        assert self.server is not None
        if self.follow_group and self.blackboard.get(SNAP_GROUP) != self._group:
            self._send()
        status = self.server.poll()
        if status is SnapStatus.SUCCEEDED:
            self.result = self.server.result
            assert self.result is not None
            what = f"group {self.result.class_id}" if self.result.is_group else self.result.target_id
            self.feedback_message = f"{what} ({self.result.confidence:.2f})"
            return Status.SUCCESS
        if status is SnapStatus.ACTIVE:
            self.feedback_message = self.server.feedback.text
            return Status.RUNNING
        self.failure = self.server.failure or SnapFailure(f"{self.server_name} {status.value}")
        self.feedback_message = self.failure.reason
        return Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self.server is not None and self.server.status is SnapStatus.ACTIVE:
            self.server.cancel()


class FirstValidAnswer(py_trees.composites.Parallel):
    """Ticks every :class:`RequestSnap` child in parallel; succeeds with the first valid answer.

    A child's answer is valid unless it ``is_group``: then its class goes to ``/snap/group``
    (narrowing the children that follow the group) and the others go on. A finished child is
    not ticked again; the composite fails only when every child has failed or given a group,
    and then ``/snap/failure`` holds their reasons. On success the running children are
    stopped (so their goals are cancelled) and ``/snap/result`` and ``/snap/server`` are set.

    Policies: ``first_valid``: the first valid answer wins (children in order on the same
    tick). ``best_within_window``: after the first valid answer, others may arrive for
    ``window_s`` seconds (on ``clock``); the most confident wins.

    Blackboard: writes ``/snap/group`` (a group answer), ``/snap/result``, ``/snap/server``,
    ``/snap/failure``.
    """

    def __init__(
        self,
        name: str,
        children: Sequence[RequestSnap],
        *,
        policy: str = "first_valid",
        window_s: float = 0.5,
        clock: Clock | None = None,
    ) -> None:
        if policy not in ("first_valid", "best_within_window"):
            raise ValueError(f"unknown snap policy {policy!r}, expected first_valid or best_within_window")
        if policy == "best_within_window" and clock is None:
            raise ValueError("best_within_window needs a clock")
        super().__init__(name=name, policy=py_trees.common.ParallelPolicy.SuccessOnOne(), children=list(children))
        self.snap_policy = policy
        self.window_s = window_s
        self.clock = clock
        self.blackboard = self.attach_blackboard_client(name=name)
        for key in (SNAP_GROUP, SNAP_RESULT, SNAP_SERVER, SNAP_FAILURE):
            self.blackboard.register_key(key=key, access=Access.WRITE)
        self._answers: list[RequestSnap] = []
        self._first_at: float | None = None

    def initialise(self) -> None:
        self._answers = []
        self._first_at = None
        self.blackboard.set(SNAP_RESULT, None)
        self.blackboard.set(SNAP_SERVER, None)
        self.blackboard.set(SNAP_FAILURE, None)

    def tick(self) -> Any:
        if self.status is not Status.RUNNING:
            for child in self.children:
                if child.status is not Status.INVALID:
                    child.stop(Status.INVALID)
            self.initialise()
        for child in self.children:
            if child.status in (Status.SUCCESS, Status.FAILURE):
                continue
            yield from child.tick()
            if child.status is Status.SUCCESS:
                assert isinstance(child, RequestSnap) and child.result is not None
                if child.result.is_group:
                    self.blackboard.set(SNAP_GROUP, child.result.class_id)
                else:
                    self._answers.append(child)
        winner = self._winner()
        if winner is not None:
            assert winner.result is not None
            self.blackboard.set(SNAP_RESULT, winner.result)
            self.blackboard.set(SNAP_SERVER, winner.server_name)
            self.feedback_message = f"{winner.server_name}: {winner.feedback_message}"
            self.current_child = winner
            self.stop(Status.SUCCESS)
        elif all(c.status in (Status.SUCCESS, Status.FAILURE) for c in self.children):
            reasons = [c.failure.reason for c in self.children if isinstance(c, RequestSnap) and c.failure]
            self.blackboard.set(SNAP_FAILURE, "; ".join(dict.fromkeys(reasons)) or "no answer")  # each reason once
            self.feedback_message = self.blackboard.get(SNAP_FAILURE)
            self.stop(Status.FAILURE)
        else:
            running = [c for c in self.children if c.status is Status.RUNNING]
            self.current_child = running[0] if running else None
            self.feedback_message = " | ".join(f"{c.name}: {c.feedback_message}" for c in running)
            self.status = Status.RUNNING
        yield self

    def _winner(self) -> RequestSnap | None:
        if not self._answers:
            return None
        if self.snap_policy == "first_valid":
            return self._answers[0]
        assert self.clock is not None
        now = self.clock()
        if self._first_at is None:
            self._first_at = now
        still_running = any(c.status is Status.RUNNING for c in self.children)
        if still_running and now - self._first_at < self.window_s:
            return None
        return max(self._answers, key=lambda c: c.result.confidence if c.result else -1.0)

    def stop(self, new_status: Status = Status.INVALID) -> None:
        super().stop(new_status)  # the Parallel's: running children are stopped (goals cancelled)


def create_snap_selection(
    name: str,
    servers: Sequence[str],
    *,
    policy: str,
    window_s: float,
    clock: Clock | None,
    follow_group: Sequence[str] = ("gesture_object",),
) -> FirstValidAnswer:
    """The parallel request to ``servers``; those in ``follow_group`` follow ``/snap/group``."""
    children = [RequestSnap(s, follow_group=s in follow_group) for s in servers]
    return FirstValidAnswer(name, children, policy=policy, window_s=window_s, clock=clock)
