"""The simulated robot as the reference's actionlib servers ``pick_action_server``,
``place_action_server`` and ``give_action_server`` (``python -m app ros robot``).

Each goal starts the skill on the robot port and polls it at 20 Hz, sending feedback
(``is_grasping``, ``feedback_msg``); a preempt stops the robot at once (the result then says
``aborted``). What the gripper holds is published, latched, on ``robot_state`` after every
skill: a client restarted, or a robot node restarted, reads it from there."""

from __future__ import annotations

from typing import Any

import actionlib
import rospy
from pointing_cell_msgs.msg import (
    GiveAction,
    GiveFeedback,
    GiveResult,
    PickAction,
    PickFeedback,
    PickResult,
    PlaceAction,
    PlaceFeedback,
    PlaceResult,
)
from std_msgs.msg import String

from app.ros.convert import ROBOT_STATE, robot_state_msg, snap_target, to_frame, vec3
from modalities.geometry.transform import RigidTransform
from skills.robot import RobotPort, SkillStatus

SERVERS = {"pick": "pick_action_server", "place": "place_action_server", "give": "give_action_server"}


class RobotActionServers:
    def __init__(self, robot: RobotPort, workplane_from_base: RigidTransform, rate_hz: float = 20.0) -> None:
        self.robot, self.workplane_from_base, self.rate_hz = robot, workplane_from_base, rate_hz
        specs: dict[str, tuple[Any, Any, Any]] = {
            "pick": (PickAction, PickFeedback, PickResult),
            "place": (PlaceAction, PlaceFeedback, PlaceResult),
            "give": (GiveAction, GiveFeedback, GiveResult),
        }
        self.state_pub = rospy.Publisher(ROBOT_STATE, String, queue_size=2, latch=True)
        self.state_pub.publish(robot_state_msg(robot.state))  # what is held, from the start
        self.servers = {}
        for skill, (action, feedback, result) in specs.items():
            server = actionlib.SimpleActionServer(
                SERVERS[skill], action, execute_cb=self._executor(skill, feedback, result), auto_start=False
            )
            self.servers[skill] = server
            server.start()

    def _start(self, skill: str, goal: Any) -> None:
        if skill == "pick":
            self.robot.pick(snap_target(goal, self.workplane_from_base))
        elif skill == "place":
            self.robot.place(to_frame(self.workplane_from_base, vec3(goal.pose)), goal.area or None)
        else:
            fetch = goal.target and goal.target != self.robot.state.holding
            self.robot.give(snap_target(goal, self.workplane_from_base) if fetch else None)

    def _executor(self, skill: str, feedback_type: Any, result_type: Any) -> Any:
        def execute(goal: Any) -> None:
            server = self.servers[skill]
            self._start(skill, goal)
            rate = rospy.Rate(self.rate_hz)
            while not rospy.is_shutdown():
                if server.is_preempt_requested():
                    self.robot.stop()
                    server.set_preempted(result_type(success=False, failure="aborted"))
                    return
                status = self.robot.poll()
                if status is SkillStatus.RUNNING:
                    holding = self.robot.state.holding is not None
                    server.publish_feedback(feedback_type(is_grasping=holding, feedback_msg=f"{skill} running"))
                    rate.sleep()
                    continue
                ok = status is SkillStatus.SUCCEEDED
                self.state_pub.publish(robot_state_msg(self.robot.state))  # before the result: never stale
                failure = "" if ok else (self.robot.failure.name if self.robot.failure else "ABORTED")
                (server.set_succeeded if ok else server.set_aborted)(result_type(success=ok, failure=failure))
                return

        return execute
