"""The robot port: pick, place, give and stop, started without blocking and polled.

The selection travels whole: ``pick`` and ``give`` receive the :class:`~skills.snap.goal.SnapResult`
(instance id, class, pose), so an adapter never has to guess the class back. Implementations:
the simulated robot (``app/sim/robot.py``) and the actionlib client of the reference's
``Pick``/``Place``/``Give`` actions (``app/ros/robot_client.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Protocol

from skills.snap.goal import SnapResult

Vec3 = tuple[float, float, float]


class SkillStatus(Enum):
    IDLE = "idle"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


class RobotFailure(Enum):
    """Why a skill failed, as the cell says it."""

    UNREACHABLE = "the target is out of reach"
    GRASP_FAILED = "the grasp failed"
    SLIPPED = "the object slipped from the gripper"
    COLLISION = "the arm touched the board"
    ABORTED = "the motion was aborted"
    NOT_HOLDING = "nothing is held"
    ALREADY_HOLDING = "something is already held"
    UNKNOWN_TARGET = "the target is not there"
    NOT_GRASPABLE = "that cannot be grasped"
    BUSY = "the robot is busy"
    NOT_ANSWERING = "the robot is not answering"
    REFUSED = "the robot refused the goal"  # one it could not read: a frame it cannot place, a class it does not know


@dataclass(frozen=True)
class RobotState:
    """``busy`` while a skill runs; ``holding``: the object instance id in the gripper, or
    None, and ``holding_class`` its class (what the robot reports, so what the cell says)."""

    busy: bool
    holding: str | None
    skill: str | None = None
    holding_class: str | None = None


@dataclass(frozen=True)
class ArmPose:
    """Where a robot's arm is (workplane frame, metres): ``links``, the origins of its links
    from the base out, the last the point between the fingertips; ``joints`` (name -> angle,
    rad, or opening, m, for the fingers), ``opening_m`` the gripper's opening, ``holding``
    the object in it (or None)."""

    links: tuple[tuple[float, float, float], ...]
    joints: tuple[tuple[str, float], ...]
    opening_m: float
    holding: str | None


class ShowsArm(Protocol):
    """A robot port that can tell where its arm is (the simulated Panda; a real robot's
    adapter may): the viewer's map and the recordings draw it."""

    def arm_pose(self) -> ArmPose: ...


class RobotPort(Protocol):
    """A robot, given its targets in the workplane frame: each adapter converts them to its
    base frame once (through the cell's ``robot.workplane_in_base``), where it moves."""

    def pick(self, target: SnapResult) -> None:
        """Start picking the selected object (``target.p_workplane``)."""

    def place(self, p_workplane: Vec3, area_id: str | None = None) -> None:
        """Start placing the held object at ``p_workplane`` (in ``area_id`` when it is an area)."""

    def give(self, target: SnapResult | None = None) -> None:
        """Start handing over ``target`` (fetching it first), or the held object if None."""

    def stop(self) -> None:
        """Stop at once; a running skill fails with ABORTED."""

    def poll(self) -> SkillStatus:
        """Advance and return the status of the last skill started."""

    @property
    def failure(self) -> RobotFailure | None: ...

    @property
    def state(self) -> RobotState: ...
