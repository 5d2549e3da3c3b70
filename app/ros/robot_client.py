"""The robot port over the reference's ``Pick``/``Place``/``Give`` actionlib servers: goals are
sent without waiting, ``poll`` reads the client's state, ``stop`` cancels at once."""

from __future__ import annotations

from typing import Any

import actionlib
from actionlib_msgs.msg import GoalStatus
from pointing_cell_msgs.msg import GiveAction, GiveGoal, PickAction, PickGoal, PlaceAction, PlaceGoal

from app.ros.convert import class_index, failure, pose_msg
from app.ros.robot_server import SERVERS
from skills.robot import RobotFailure, RobotState, SkillStatus, Vec3

_DONE = {GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.PREEMPTED, GoalStatus.REJECTED, GoalStatus.RECALLED,
         GoalStatus.LOST}  # fmt: skip


class RobotUnavailableError(RuntimeError):
    """An action server is not there."""


class ActionRobot:
    """:class:`~skills.robot.RobotPort` over actionlib.

    Args:
        classes: the cell's class ids, for the reference's int16 ``target_id``.
        class_of: object instance id -> class id (for ``target_id``), when known.

    ``connect`` waits for the three servers; ``holding`` is tracked from the skills' results.
    """

    def __init__(self, classes: list[str], class_of: Any = None) -> None:
        self.classes, self.class_of = classes, class_of or (lambda _: None)
        self.clients = {
            "pick": actionlib.SimpleActionClient(SERVERS["pick"], PickAction),
            "place": actionlib.SimpleActionClient(SERVERS["place"], PlaceAction),
            "give": actionlib.SimpleActionClient(SERVERS["give"], GiveAction),
        }
        self._skill: str | None = None
        self._target: str | None = None
        self._holding: str | None = None
        self._status = SkillStatus.IDLE
        self._failure: RobotFailure | None = None

    def connect(self, wait_s: float = 10.0) -> None:
        """Wait up to ``wait_s`` for each server.

        Raises:
            RobotUnavailableError: a server is not there.
        """
        import rospy

        for skill, client in self.clients.items():
            if not client.wait_for_server(rospy.Duration(wait_s)):
                raise RobotUnavailableError(f"the {SERVERS[skill]} action server is not there after {wait_s:.0f} s")

    def _send(self, skill: str, goal: Any, target: str | None) -> None:
        if self._status is SkillStatus.RUNNING:
            self._failure = RobotFailure.BUSY
            return
        self._skill, self._target, self._status, self._failure = skill, target, SkillStatus.RUNNING, None
        self.clients[skill].send_goal(goal)

    def pick(self, target_id: str, p_base: Vec3) -> None:
        goal = PickGoal(target_id=class_index(self.classes, self.class_of(target_id)), pose=pose_msg(p_base),
                        target=target_id)  # fmt: skip
        self._send("pick", goal, target_id)

    def place(self, p_base: Vec3, area_id: str | None = None) -> None:
        self._send("place", PlaceGoal(pose=pose_msg(p_base), area=area_id or ""), self._holding)

    def give(self, target_id: str | None = None, p_base: Vec3 | None = None) -> None:
        goal = GiveGoal(target_id=class_index(self.classes, self.class_of(target_id)),
                        pose=pose_msg(p_base or (0.0, 0.0, 0.0)), target=target_id or "")  # fmt: skip
        self._send("give", goal, target_id or self._holding)

    def stop(self) -> None:
        if self._status is SkillStatus.RUNNING and self._skill is not None:
            self.clients[self._skill].cancel_all_goals()
            self._status, self._failure = SkillStatus.FAILED, RobotFailure.ABORTED

    def poll(self) -> SkillStatus:
        if self._status is not SkillStatus.RUNNING or self._skill is None:
            return self._status
        client = self.clients[self._skill]
        state = client.get_state()
        if state not in _DONE:
            return self._status
        result = client.get_result()
        if state == GoalStatus.SUCCEEDED and result is not None and result.success:
            self._status = SkillStatus.SUCCEEDED
            self._holding = self._target if self._skill == "pick" else None
        else:
            self._status = SkillStatus.FAILED
            self._failure = failure(result.failure) if result is not None and result.failure else RobotFailure.ABORTED
        return self._status

    @property
    def failure(self) -> RobotFailure | None:
        return self._failure

    @property
    def state(self) -> RobotState:
        return RobotState(self._status is SkillStatus.RUNNING, self._holding, self._skill)
