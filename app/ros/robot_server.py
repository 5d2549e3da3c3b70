"""The simulated robot as the reference's actionlib servers ``pick_action_server``,
``place_action_server`` and ``give_action_server`` (``python -m app ros robot``).

Each goal starts the skill on the robot port and polls it at 20 Hz, sending feedback
(``is_grasping``, ``feedback_msg``); a preempt stops the robot at once (the result then says
``aborted``). What the gripper holds is published, latched, on ``robot_state`` after every
skill: a client restarted, or a robot node restarted, reads it from there.

A goal's pose is read in the frame its header names (:class:`~app.ros.frames.CellFrames`: the
cell's own frames, tf for others); a goal whose frame cannot be placed, or whose class name and
id disagree with this node's cell file, is rejected with the reason, and the robot never moves
on it."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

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
from pointing_cell_msgs.msg import RobotState as RobotStateMsg
from sensor_msgs.msg import JointState

from app.ros.convert import in_workplane, joint_state_msg, robot_state_msg, snap_target, transform_stamped, vec3
from app.ros.frames import CellFrames
from app.ros.master import ending, quiet_on_shutdown
from app.ros.topics import JOINT_STATES, ROBOT_DESCRIPTION, ROBOT_STATE
from modalities.geometry.transform import RigidTransform
from skills.robot import RobotFailure, RobotPort, ShowsArm, SkillStatus

if TYPE_CHECKING:
    from app.cell import CellConfig
    from app.sim.robot import SimulatedRobot

SERVERS = {"pick": "pick_action_server", "place": "place_action_server", "give": "give_action_server"}


class RobotActionServers:
    def __init__(self, robot: RobotPort, classes: list[str], frames: CellFrames, rate_hz: float = 20.0) -> None:
        """``classes``: the cell file's (a goal's class id is checked against its name);
        ``frames``: where goals' poses are placed."""
        self.robot, self.classes, self.frames, self.rate_hz = robot, classes, frames, rate_hz
        specs: dict[str, tuple[Any, Any, Any]] = {
            "pick": (PickAction, PickFeedback, PickResult),
            "place": (PlaceAction, PlaceFeedback, PlaceResult),
            "give": (GiveAction, GiveFeedback, GiveResult),
        }
        self.state_pub = rospy.Publisher(ROBOT_STATE, RobotStateMsg, queue_size=2, latch=True)
        self.state_pub.publish(robot_state_msg(robot.state, rospy.Time.now()))  # what is held, from the start
        self.servers = {}
        for skill, (action, feedback, result) in specs.items():
            server = actionlib.SimpleActionServer(
                SERVERS[skill], action, execute_cb=self._executor(skill, feedback, result), auto_start=False
            )
            self.servers[skill] = server
            server.start()

    def _start(self, skill: str, goal: Any) -> None:
        """The skill started on the robot port.

        Raises:
            LookupError: the goal's frame cannot be placed; ValueError: its class disagrees.
        """
        workplane_from = self.frames.workplane_from
        if skill == "pick":
            self.robot.pick(snap_target(goal, self.classes, workplane_from))
        elif skill == "place":
            self.robot.place(in_workplane(vec3(goal.pose.pose), goal.pose.header.frame_id, workplane_from),
                             goal.area or None)  # fmt: skip
        else:
            fetch = goal.target and goal.target != self.robot.state.holding
            self.robot.give(snap_target(goal, self.classes, workplane_from) if fetch else None)

    def _executor(self, skill: str, feedback_type: Any, result_type: Any) -> Any:
        def execute(goal: Any) -> None:
            with quiet_on_shutdown():
                run(goal)
            server = self.servers[skill]
            if server.is_active():  # ended by a shutdown: a terminal state here, or actionlib fails setting one
                with quiet_on_shutdown():
                    self.robot.stop()
                    server.set_aborted(result_type(success=False, failure="aborted"), text="the robot node is ending")

        def run(goal: Any) -> None:
            server = self.servers[skill]
            try:
                self._start(skill, goal)
            except (LookupError, ValueError) as e:
                rospy.logerr(f"{SERVERS[skill]}: goal refused: {e}")
                server.set_aborted(result_type(success=False, failure=RobotFailure.REFUSED.name), text=str(e))
                return
            rate = rospy.Rate(self.rate_hz)
            while not ending():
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
                self.state_pub.publish(robot_state_msg(self.robot.state, rospy.Time.now()))  # before the result
                failure = "" if ok else (self.robot.failure.name if self.robot.failure else "ABORTED")
                (server.set_succeeded if ok else server.set_aborted)(result_type(success=ok, failure=failure))
                return

        return execute


class ArmStatePublisher:
    """The simulated Panda as RViz's RobotModel reads it: the URDF (:func:`~app.sim.panda.urdf_text`)
    on the ``robot_description`` parameter, set once, and its joints on ``joint_states`` at
    ``rate_hz``; ``robot_state_publisher`` (started beside the simulated robot by
    ``cell.launch`` and ``sim_cell.launch``) puts the links on tf from them. The URDF's root is
    ``panda_link0``: a cell whose base frame has another name gets an identity transform from
    it, static."""

    def __init__(self, robot: ShowsArm, base_frame: str, rate_hz: float = 20.0) -> None:
        from app.sim import panda

        self.robot = robot
        rospy.set_param(ROBOT_DESCRIPTION, panda.urdf_text())
        self.joints = rospy.Publisher(JOINT_STATES, JointState, queue_size=10)
        if base_frame != panda.ROOT_LINK:
            import tf2_ros

            self.static = tf2_ros.StaticTransformBroadcaster()
            self.static.sendTransform(transform_stamped(RigidTransform.identity(), base_frame, panda.ROOT_LINK,
                                                        rospy.Time.now()))  # fmt: skip
        self.timer = rospy.Timer(rospy.Duration(1.0 / rate_hz), self._publish)

    def _publish(self, _: Any) -> None:
        with quiet_on_shutdown():
            self.joints.publish(joint_state_msg(self.robot.arm_pose(), rospy.Time.now()))


def serve_simulated_robot(robot: SimulatedRobot, cell: CellConfig, frames: CellFrames) -> None:
    """The simulated Panda on ROS: its three action servers and its arm (:class:`ArmStatePublisher`)."""
    RobotActionServers(robot, list(cell.classes), frames)
    ArmStatePublisher(robot, cell.robot.base_frame)
