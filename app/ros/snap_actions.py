"""Snap-to-target over actionlib: each strategy's in-process :class:`SnapServer` behind a
``Snap`` action server (``python -m app ros snap``), and :class:`ActionSnapServer`, the
:class:`SnapServerPort` the decision layer uses in ROS.

Action names: ``snap_gest_obj``, ``snap_gest_loc``, ``snap_speech_obj`` and ``snap_speech_loc``
(the reference's, without its hand suffix)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from pointing_cell_msgs.msg import SnapAction
from pointing_cell_msgs.msg import SnapFeedback as SnapFeedbackMsg
from pointing_cell_msgs.msg import SnapResult as SnapResultMsg

from app.ros.convert import snap_goal, snap_goal_msg, snap_result, snap_result_msg
from app.ros.frames import CellFrames
from app.ros.liveness import action_server_alive
from app.ros.master import ending, quiet_on_shutdown
from skills.snap.goal import SnapFailure, SnapFeedback, SnapGoal, SnapResult
from skills.snap.server import SnapServer, SnapStatus

ACTION_NAMES = {"gesture_object": "snap_gest_obj", "gesture_area": "snap_gest_loc",
                "speech_object": "snap_speech_obj", "speech_area": "snap_speech_loc"}  # fmt: skip


class SnapActionServers:
    """One actionlib server per in-process snap server, each goal polled at ``rate_hz``."""

    def __init__(self, servers: dict[str, SnapServer], classes: Sequence[str], frames: CellFrames,
                 rate_hz: float = 30.0) -> None:  # fmt: skip
        """``frames``: the robot's mount (the result's pose is stamped in its base frame)."""
        self.servers, self.classes, self.rate_hz = servers, list(classes), rate_hz
        self.frames = frames
        self.actions = {}
        for name, server in servers.items():
            action = actionlib.SimpleActionServer(ACTION_NAMES.get(name, f"snap_{name}"), SnapAction,
                                                  execute_cb=self._executor(server), auto_start=False)  # fmt: skip
            self.actions[name] = action
            action.start()

    def _executor(self, server: SnapServer) -> Any:
        def execute(goal_msg: Any) -> None:
            with quiet_on_shutdown():
                run(goal_msg)
            action = self.actions[server.name]
            if action.is_active():  # ended by a shutdown: a terminal state here, or actionlib fails setting one
                with quiet_on_shutdown():
                    server.cancel()
                    action.set_aborted(SnapResultMsg(target_id=-1), text="the snap node is ending")

        def run(goal_msg: Any) -> None:
            action = self.actions[server.name]
            try:
                goal = snap_goal(goal_msg, self.classes)
            except ValueError as e:
                rospy.logerr(f"snap {server.name}: goal refused: {e}")
                action.set_aborted(SnapResultMsg(target_id=-1), text=f"refused: {e}")
                return
            server.send(goal)
            rate = rospy.Rate(self.rate_hz)
            while not ending():
                if action.is_preempt_requested():
                    server.cancel()
                    action.set_preempted()
                    return
                status = server.poll()
                if status is SnapStatus.ACTIVE:
                    action.publish_feedback(SnapFeedbackMsg(feedback_msg=server.feedback.text))
                    rate.sleep()
                    continue
                if status is SnapStatus.SUCCEEDED and server.result is not None:
                    frames = self.frames
                    action.set_succeeded(snap_result_msg(server.result, self.classes, frames.base_frame,
                                                         frames.base_from_workplane, rospy.Time.now()))  # fmt: skip
                else:
                    reason = server.failure.reason if server.failure else "cancelled"
                    action.set_aborted(SnapResultMsg(target_id=-1), text=reason)
                return

        return execute


class ActionSnapServer:
    """:class:`~skills.snap.server.SnapServerPort` over a ``Snap`` action server. A server that
    goes away mid-goal makes the goal abort ("the snap server is gone")."""

    def __init__(self, name: str, classes: Sequence[str], frames: CellFrames) -> None:
        self.name, self.classes, self.frames = name, list(classes), frames
        self.client = actionlib.SimpleActionClient(ACTION_NAMES.get(name, f"snap_{name}"), SnapAction)
        self.status = SnapStatus.IDLE
        self._goal: SnapGoal | None = None
        self._result: SnapResult | None = None
        self._failure: SnapFailure | None = None
        self._feedback = SnapFeedback("")

    def connect(self, wait_s: float) -> bool:
        return bool(self.client.wait_for_server(rospy.Duration(wait_s)))

    def send(self, goal: SnapGoal) -> None:
        self._goal, self._result, self._failure = goal, None, None
        self.status = SnapStatus.ACTIVE
        self.client.send_goal(snap_goal_msg(goal, self.classes), feedback_cb=self._on_feedback)

    def _on_feedback(self, msg: Any) -> None:
        self._feedback = SnapFeedback(msg.feedback_msg)

    def poll(self) -> SnapStatus:
        if self.status is not SnapStatus.ACTIVE or self._goal is None:
            return self.status
        if not action_server_alive(self.client):
            self._failure, self.status = SnapFailure(f"the snap server {self.name} is gone"), SnapStatus.ABORTED
            return self.status
        state = self.client.get_state()
        if state == GoalStatus.SUCCEEDED:
            msg = self.client.get_result()
            if msg is None:  # actionlib sets the state before the result arrives: it comes with the next poll
                return self.status
            try:
                self._result = snap_result(msg, self._goal.target, self.name, self.classes, self.frames.workplane_from)
            except (LookupError, ValueError) as e:  # never a motion on an answer this node cannot read
                rospy.logerr(f"{self.name}: answer refused: {e}")
                self._failure = SnapFailure(f"the answer of {self.name} was refused: {e}")
                self.status = SnapStatus.ABORTED
                return self.status
            self.status = SnapStatus.SUCCEEDED
        elif state in (GoalStatus.ABORTED, GoalStatus.REJECTED, GoalStatus.LOST):
            self._failure = SnapFailure(self.client.get_goal_status_text() or f"{self.name} gave up")
            self.status = SnapStatus.ABORTED
        elif state in (GoalStatus.PREEMPTED, GoalStatus.RECALLED):
            self.status = SnapStatus.CANCELLED
        return self.status

    def cancel(self) -> None:
        if self.status is SnapStatus.ACTIVE:
            self.client.cancel_goal()
            self.status = SnapStatus.CANCELLED

    @property
    def result(self) -> SnapResult | None:
        return self._result

    @property
    def failure(self) -> SnapFailure | None:
        return self._failure

    @property
    def feedback(self) -> SnapFeedback:
        return self._feedback
