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


@pytest.fixture()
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


PICK_THEN_PLACE = """
- {at: 2.0, say: pick}
- {at: 2.5, point: bb1, for: 2.0}
- {at: 9.0, say: place}
- {at: 9.5, point: right_area, for: 2.0}
"""
STOP_DURING_PICK = """
- {at: 2.0, say: pick}
- {at: 2.5, point: bb1, for: 2.0}
- {at: 5.5, say: stop}
"""
PICK_WITHOUT_POINTING = """
- {at: 2.0, say: pick}
"""


def _scenario(path, script):
    path.write_text("name: ros\nseed: 1\noperator: {hand: right, pointing: exact}\nuntil: 30\nexpect: []\nscript:"
                    + script)  # fmt: skip
    return path


def _start(env, *args):
    return subprocess.Popen([sys.executable, "-m", "app", "ros", *args], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip


def _heard(said, wanted, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if any(wanted in line for line in said):
            return True
        time.sleep(0.1)
    return False


@pytest.fixture()
def ros_cell(roscore, tmp_path, request):
    """A whole cell in ROS: the simulated cell (and its robot), the snap servers, the decision
    layer; ``said`` collects ``feedback_text``."""
    from std_msgs.msg import String

    said: list[str] = []
    sub = rospy.Subscriber("feedback_text", String, lambda m: said.append(m.data))
    nodes = {"sim_cell": _start(roscore, "sim_cell", "--scenario", str(_scenario(tmp_path / "s.yaml", request.param))),
             "snap": _start(roscore, "snap"), "decision": _start(roscore, "decision")}  # fmt: skip
    yield nodes, said
    sub.unregister()
    for node in nodes.values():
        if node.poll() is None:
            node.terminate()
    for node in nodes.values():
        node.wait(timeout=30)


@pytest.mark.parametrize("ros_cell", [PICK_THEN_PLACE], indirect=True)
def test_a_whole_pick_then_place_through_topics_and_actions(ros_cell):
    nodes, said = ros_cell
    assert _heard(said, "Placed the big bolt in the right area.", 60), (said, nodes["decision"].poll())
    assert any("Picked the big bolt." in s for s in said)


@pytest.mark.parametrize("ros_cell", [STOP_DURING_PICK], indirect=True)
def test_stop_cancels_the_running_pick_action(ros_cell):
    _, said = ros_cell
    assert _heard(said, "Stop received. Task aborted.", 60), said
    time.sleep(4.0)  # the pick would have ended by now
    assert not any("Picked the big bolt." in s for s in said), said


@pytest.mark.parametrize("ros_cell", [PICK_WITHOUT_POINTING], indirect=True)
def test_a_snap_server_killed_mid_goal_is_said_and_the_tree_goes_idle(ros_cell):
    nodes, said = ros_cell
    assert _heard(said, "Which item should be picked?", 60), said
    nodes["snap"].kill()
    assert _heard(said, "is gone", 30), said
    assert nodes["decision"].poll() is None  # still running, back to idle
