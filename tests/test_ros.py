"""ROS integration on a real roscore (Debian's ros_comm): the robot's action servers and
clients. Skipped, with the reason, where ROS is not installed."""

import os
import socket
import subprocess
import sys
import time

import pytest

from .conftest import ROOT

pytestmark = pytest.mark.ros

rospy = pytest.importorskip("rospy", reason="Debian's ROS packages are not installed (make test installs them)")
pytest.importorskip("pointing_cell_msgs", reason="the cell's messages are not generated (python -m app ros-msgs)")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def roscore():
    port = _free_port()
    env = {**os.environ, "ROS_MASTER_URI": f"http://localhost:{port}", "ROS_HOME": str(ROOT / ".venv" / "ros-home")}
    core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.environ.update({"ROS_MASTER_URI": env["ROS_MASTER_URI"], "ROS_HOME": env["ROS_HOME"]})
    import rosgraph

    deadline = time.monotonic() + 30
    while not rosgraph.is_master_online():
        assert time.monotonic() < deadline, "roscore did not come up"
        time.sleep(0.2)
    rospy.init_node("cell_tests", anonymous=True, disable_signals=True)
    yield env
    rospy.signal_shutdown("tests done")
    core.terminate()
    core.wait(timeout=30)


@pytest.fixture(scope="module")
def robot_node(roscore):
    node = subprocess.Popen([sys.executable, "-m", "app", "ros", "robot"], cwd=ROOT, env=roscore,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    yield node
    node.terminate()
    node.wait(timeout=30)


def _wait(robot, timeout=20.0):
    from skills.robot import SkillStatus

    deadline = time.monotonic() + timeout
    while robot.poll() is SkillStatus.RUNNING:
        assert time.monotonic() < deadline, "the skill did not end"
        time.sleep(0.05)
    return robot.poll()


def test_pick_then_place_through_the_action_servers(cell, robot_node):
    from app.ros.robot_client import ActionRobot
    from skills.robot import SkillStatus

    robot = ActionRobot(list(cell.classes), {o.id: o.class_id for o in cell.objects}.get)
    robot.connect(wait_s=30)
    bb1 = next(o for o in cell.objects if o.id == "bb1")
    robot.pick("bb1", tuple(cell.robot.base_from_workplane.apply([*bb1.at, 0.0]).tolist()))
    assert robot.state.busy and _wait(robot) is SkillStatus.SUCCEEDED
    assert robot.state.holding == "bb1"
    area = cell.areas["right_area"]
    robot.place(tuple(cell.robot.base_from_workplane.apply([*area.center, 0.0]).tolist()), "right_area")
    assert _wait(robot) is SkillStatus.SUCCEEDED and robot.state.holding is None


def test_stop_cancels_a_running_action(cell, robot_node):
    from app.ros.robot_client import ActionRobot
    from skills.robot import RobotFailure, SkillStatus

    robot = ActionRobot(list(cell.classes))
    robot.connect(wait_s=30)
    sb1 = next(o for o in cell.objects if o.id == "sb1")
    robot.pick("sb1", tuple(cell.robot.base_from_workplane.apply([*sb1.at, 0.0]).tolist()))
    time.sleep(0.5)
    robot.stop()
    assert robot.poll() is SkillStatus.FAILED and robot.failure is RobotFailure.ABORTED
    client = robot.clients["pick"]
    client.wait_for_result(rospy.Duration(10))
    result = client.get_result()
    assert result is not None and not result.success and result.failure == "aborted"
