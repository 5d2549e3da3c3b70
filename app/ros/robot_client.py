"""The robot port over the reference's ``Pick``/``Place``/``Give`` actionlib servers: goals are
sent without waiting, ``poll`` reads the client's state, ``stop`` cancels at once."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import actionlib
from actionlib_msgs.msg import GoalStatus
from pointing_cell_msgs.msg import GiveAction, GiveGoal, PickAction, PickGoal, PlaceAction, PlaceGoal

from app.errors import InputError
from app.ros.convert import class_index, failure, held, pose_stamped, to_frame
from app.ros.frames import CellFrames
from app.ros.liveness import action_server_alive
from app.ros.robot_server import SERVERS
from app.ros.topics import ROBOT_STATE
from modalities.cell import ObjectClass
from skills.robot import RobotFailure, RobotState, SkillStatus, Vec3
from skills.snap.goal import SnapResult

_DONE = {GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.PREEMPTED, GoalStatus.REJECTED, GoalStatus.RECALLED,
         GoalStatus.LOST}  # fmt: skip


class RobotUnavailableError(InputError):
    """An action server is not there (the robot's node is not running, or another master)."""


class ActionRobot:
    """:class:`~skills.robot.RobotPort` over actionlib.

    Args:
        classes: the cell's classes: their order gives the reference's int16 ``target_id``,
            and each goal carries the selected class with its grasp width and force. A class
            that is not graspable is refused here too (``NOT_GRASPABLE``), never sent.

    ``connect`` waits for the three servers; ``holding`` is what the robot last said on
    ``robot_state`` (latched), tracked from the skills' results where a robot does not say it.
    A server that stops answering mid-skill fails the skill (``NOT_ANSWERING``).
    """

    def __init__(self, classes: Mapping[str, ObjectClass], frames: CellFrames) -> None:
        """``frames``: the robot's mount; goals carry their poses stamped in its base frame."""
        self.catalogue = classes
        self.frames = frames
        self.classes = list(classes)
        self.clients = {
            "pick": actionlib.SimpleActionClient(SERVERS["pick"], PickAction),
            "place": actionlib.SimpleActionClient(SERVERS["place"], PlaceAction),
            "give": actionlib.SimpleActionClient(SERVERS["give"], GiveAction),
        }
        self._skill: str | None = None
        self._target: tuple[str, str | None] | None = None
        self._holding: tuple[str, str | None] | None = None
        self._status = SkillStatus.IDLE
        self._failure: RobotFailure | None = None
        from pointing_cell_msgs.msg import RobotState as RobotStateMsg

        from app.ros.master import subscribe

        self._state_sub = subscribe(ROBOT_STATE, RobotStateMsg, self._robot_says, queue_size=2)

    def _robot_says(self, msg: Any) -> None:
        """The robot's word on what it holds wins over what the client tracked."""
        self._holding = held(msg)

    def connect(self, wait_s: float = 10.0) -> None:
        """Wait up to ``wait_s`` for each server.

        Raises:
            RobotUnavailableError: a server is not there.
        """
        import rospy

        for skill, client in self.clients.items():
            if not client.wait_for_server(rospy.Duration(wait_s)):
                raise RobotUnavailableError(f"the {SERVERS[skill]} action server is not there after {wait_s:.0f} s")

    def _send(self, skill: str, goal: Any, target: tuple[str, str | None] | None) -> None:
        if self._status is SkillStatus.RUNNING:
            self._failure = RobotFailure.BUSY
            return
        self._skill, self._target, self._status, self._failure = skill, target, SkillStatus.RUNNING, None
        self.clients[skill].send_goal(goal)

    def _refuse(self, skill: str, failure: RobotFailure) -> None:
        self._skill, self._status, self._failure = skill, SkillStatus.FAILED, failure

    def _object_fields(self, target: SnapResult) -> dict[str, Any] | None:
        """The goal's fields for ``target``; None when its class may not be grasped."""
        c = self.catalogue.get(target.class_id or "")
        if c is None or not c.graspable:
            return None
        return {"target_id": class_index(self.classes, c.id), "pose": self._pose(target.p_workplane),
                "target": target.target_id,
                "target_class": c.id, "grasp_width": c.grasp_width_m, "grasp_force": c.grasp_force_n}  # fmt: skip

    def _pose(self, p_workplane: Vec3 | None) -> Any:
        """A goal's pose, stamped in the base frame (None: the origin, a pose the goal ignores)."""
        import rospy

        p_base = (0.0, 0.0, 0.0) if p_workplane is None else to_frame(self.frames.base_from_workplane, p_workplane)
        return pose_stamped(p_base, self.frames.base_frame, rospy.Time.now())

    def pick(self, target: SnapResult) -> None:
        fields = self._object_fields(target)
        if fields is None:
            return self._refuse("pick", RobotFailure.NOT_GRASPABLE)
        self._send("pick", PickGoal(**fields), (target.target_id, target.class_id))

    def place(self, p_workplane: Vec3, area_id: str | None = None) -> None:
        self._send("place", PlaceGoal(pose=self._pose(p_workplane), area=area_id or ""), self._holding)

    def give(self, target: SnapResult | None = None) -> None:
        if target is None or (self._holding is not None and target.target_id == self._holding[0]):
            held_class = self._holding[1] if self._holding else None
            goal = GiveGoal(target_id=class_index(self.classes, held_class), pose=self._pose(None),
                            target="", target_class=held_class or "")  # fmt: skip
            return self._send("give", goal, self._holding)
        fields = self._object_fields(target)
        if fields is None:
            return self._refuse("give", RobotFailure.NOT_GRASPABLE)
        self._send("give", GiveGoal(**fields), (target.target_id, target.class_id))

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
            if not action_server_alive(client):  # the robot's node died mid-skill: never wait for ever
                self._status, self._failure = SkillStatus.FAILED, RobotFailure.NOT_ANSWERING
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
        held = self._holding
        return RobotState(self._status is SkillStatus.RUNNING, held[0] if held else None, self._skill,
                          held[1] if held else None)  # fmt: skip
