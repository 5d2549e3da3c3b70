"""ROS integration on a real roscore (Debian's ros_comm): the robot's action servers and
clients. Skipped, with the reason, where ROS is not installed."""

import dataclasses
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from .conftest import ROOT
from .ros_support import _end, _frames, _free_port, _heard, _scenario, _start, _terminate

pytestmark = [pytest.mark.ros, pytest.mark.slow]

rospy = pytest.importorskip("rospy", reason="Debian's ROS packages are not installed (make test installs them)")
pytest.importorskip("pointing_cell_msgs", reason="the cell's messages are not generated (python -m app ros-msgs)")


@pytest.fixture()
def robot_node(roscore):
    node = subprocess.Popen([sys.executable, "-m", "app", "ros", "robot"], cwd=ROOT, env=roscore,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    yield node
    _end(node)


def _wait(robot, timeout=20.0):
    from skills.robot import SkillStatus

    deadline = time.monotonic() + timeout
    while robot.poll() is SkillStatus.RUNNING:
        assert time.monotonic() < deadline, "the skill did not end"
        time.sleep(0.05)
    return robot.poll()


def _selected(cell, oid):
    """The selection of a world object, as a snap server answers it."""
    from skills.snap.goal import SnapResult, TargetType

    obj = next(o for o in cell.objects if o.id == oid)
    return SnapResult(oid, TargetType.OBJECT, obj.class_id, (*obj.at, 0.0), False, 1.0, "test")


def test_pick_then_place_through_the_action_servers(cell, robot_node):
    from pointing_cell_msgs.msg import PickActionGoal

    from app.ros.robot_client import ActionRobot
    from skills.robot import RobotFailure, SkillStatus

    goals: list = []
    sub = rospy.Subscriber("/pick_action_server/goal", PickActionGoal, goals.append)
    robot = ActionRobot(cell.classes, _frames(cell))
    robot.connect(wait_s=30)
    hole = dataclasses.replace(_selected(cell, "bb1"), target_id="hole1", class_id="bolt_hole")
    robot.pick(hole)  # a class that is not graspable never leaves the client
    assert robot.poll() is SkillStatus.FAILED and robot.failure is RobotFailure.NOT_GRASPABLE
    robot.pick(_selected(cell, "bb1"))
    assert robot.state.busy and _wait(robot) is SkillStatus.SUCCEEDED
    assert robot.state.holding == "bb1" and robot.state.holding_class == "big_bolt"
    sub.unregister()
    assert len(goals) == 1, "only the graspable pick was sent"
    goal, big_bolt = goals[0].goal, cell.classes["big_bolt"]
    assert (goal.target, goal.target_class, goal.target_id) == ("bb1", "big_bolt", list(cell.classes).index("big_bolt"))
    assert math.isclose(goal.grasp_width, big_bolt.grasp_width_m, rel_tol=1e-6)
    assert math.isclose(goal.grasp_force, big_bolt.grasp_force_n, rel_tol=1e-6)

    area = cell.areas["right_area"]
    robot.place((*area.center, 0.0), "right_area")
    assert _wait(robot) is SkillStatus.SUCCEEDED and robot.state.holding is None


def test_stop_cancels_a_running_action(cell, robot_node):
    from app.ros.robot_client import ActionRobot
    from skills.robot import RobotFailure, SkillStatus

    robot = ActionRobot(cell.classes, _frames(cell))
    robot.connect(wait_s=30)
    robot.pick(_selected(cell, "sb1"))
    time.sleep(0.5)
    robot.stop()
    assert robot.poll() is SkillStatus.FAILED and robot.failure is RobotFailure.ABORTED
    client = robot.clients["pick"]
    client.wait_for_result(rospy.Duration(10))
    result = client.get_result()
    assert result is not None and not result.success and result.failure == "aborted"


def test_a_robot_node_dying_mid_pick_fails_the_skill_instead_of_waiting(cell, roscore):
    from app.ros.robot_client import ActionRobot
    from skills.robot import RobotFailure, SkillStatus

    node = subprocess.Popen([sys.executable, "-m", "app", "ros", "robot"], cwd=ROOT, env=roscore,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        robot = ActionRobot(cell.classes, _frames(cell))
        robot.connect(wait_s=30)
        robot.pick(_selected(cell, "bb2"))
        time.sleep(0.5)
        assert robot.poll() is SkillStatus.RUNNING
        node.kill()  # the robot's node dies while it picks
        node.wait(timeout=30)
        deadline = time.monotonic() + 10
        while robot.poll() is SkillStatus.RUNNING and time.monotonic() < deadline:
            time.sleep(0.1)
        assert robot.poll() is SkillStatus.FAILED and robot.failure is RobotFailure.NOT_ANSWERING
        assert time.monotonic() < deadline - 5  # within the liveness limit (2 s), not at the test's end
    finally:
        if node.poll() is None:
            node.kill()


STOP_DURING_PICK = """
- {at: 2.0, say: pick}
- {at: 2.5, point: bb1, for: 2.0}
- {at: 5.5, say: stop}
"""
PICK_WITHOUT_POINTING = """
- {at: 2.0, say: pick}
"""


@pytest.fixture()
def ros_cell(roscore, tmp_path, request):
    """A whole cell in ROS: the simulated cell (and its robot), the snap servers, the decision
    layer; ``said`` collects ``feedback_text``."""
    from std_msgs.msg import String

    said: list[str] = []
    sub = rospy.Subscriber("feedback_text", String, lambda m: said.append(m.data))
    viewer = _free_port()
    nodes = {"sim_cell": _start(roscore, "sim_cell", "--scenario", str(_scenario(tmp_path / "s.yaml", request.param))),
             "snap": _start(roscore, "snap"),
             "decision": _start(roscore, "decision", "--viewer", f"127.0.0.1:{viewer}",
                                "--record", str(tmp_path / "decision.mcap"))}  # fmt: skip
    nodes["decision"].viewer = f"http://127.0.0.1:{viewer}"
    nodes["decision"].recording = tmp_path / "decision.mcap"
    yield nodes, said
    sub.unregister()
    for node in nodes.values():
        _terminate(node)  # all at once, each once
    for node in nodes.values():
        _end(node)


def test_a_whole_session_runs_from_the_launch_file_on_its_scenarios_world(roscore, tmp_path):
    """T2 has a world of its own (eight bolts, a big and a small area the default cell does
    not have): the launch file gives the scenario to every node, so "place it in the small
    area" is understood by the decision node and the snap servers."""
    from std_msgs.msg import String

    said: list[str] = []
    sub = rospy.Subscriber("feedback_text", String, lambda m: said.append(m.data))
    env = {**roscore, "ROS_PACKAGE_PATH": str(ROOT / ".venv" / "ros")}
    t2 = ROOT / "tests" / "scenarios" / "t2_group_right.yaml"
    log = tmp_path / "launch.err"  # a file, not a pipe: a full pipe nobody reads blocks the nodes writing to it
    with log.open("w") as err:
        launch = subprocess.Popen(["roslaunch", "pointing_cell", "sim_cell.launch", f"scenario:={t2}"],
                                  env=env, stdout=subprocess.DEVNULL, stderr=err, text=True)  # fmt: skip
    try:
        assert _heard(said, "Placed the small bolt in the small area.", 120), (said, log.read_text()[-6000:])
        assert any("Placed the big bolt in the big area." in s for s in said), said
    finally:
        sub.unregister()
        launch.send_signal(signal.SIGINT)
        launch.wait(timeout=60)


@pytest.mark.parametrize("ros_cell", [STOP_DURING_PICK], indirect=True)
def test_stop_cancels_the_running_pick_action(ros_cell):
    import json
    import urllib.request

    nodes, said = ros_cell
    assert _heard(said, "Stop received. Task aborted.", 60), said

    def ticks():  # the decision node's viewer sees every tick: what was said, the robot's state
        with urllib.request.urlopen(f"{nodes['decision'].viewer}/api/ticks?since=-1", timeout=10) as r:
            return json.load(r)["ticks"]

    def robot_came_to_rest():  # an event, not a sleep: a tick after the stop where the robot is idle
        seen = ticks()
        stop = next((k for k, t in enumerate(seen) if "Stop received. Task aborted." in t["said"]), None)
        states = [t["blackboard"]["/inputs/robot"] for t in seen if "/inputs/robot" in t["blackboard"]]  # changes
        return stop is not None and bool(states) and states[-1]["busy"] is False and states[-1]["holding"] is None

    deadline = time.monotonic() + 60
    while not robot_came_to_rest():
        assert time.monotonic() < deadline, "the robot never came to rest after the stop"
        time.sleep(0.2)
    assert not any("Picked the big bolt." in s for s in said), said  # and, at rest with nothing, it never will
    ended = time.time_ns()
    _end(nodes["decision"])  # its recording is closed as it shuts down
    from mcap.reader import make_reader

    from app.sim.replay import read_recording

    recording = read_recording(nodes["decision"].recording)
    calls = [m["call"] for m in recording.of("/robot")]
    assert "pick" in calls and "stop" in calls[calls.index("pick") :], calls
    assert any("Stop received. Task aborted." in m["message"] for m in recording.of("/events"))
    with nodes["decision"].recording.open("rb") as f:
        times = [m.log_time for _, _, m in make_reader(f).iter_messages()]
    assert ended - 600 * 10**9 < min(times) <= max(times) <= ended  # on the wall clock, during this test


@pytest.mark.parametrize("ros_cell", [PICK_WITHOUT_POINTING], indirect=True)
def test_a_snap_server_killed_mid_goal_is_said_and_the_tree_goes_idle(ros_cell):
    nodes, said = ros_cell
    assert _heard(said, "Which item should be picked?", 60), said
    nodes["snap"].kill()
    assert _heard(said, "is gone", 30), said
    assert nodes["decision"].poll() is None  # still running, back to idle


def test_conversions_round_trip(cell):
    import numpy as np

    from app.ros import convert
    from modalities.keypoints import layout

    depth = (np.arange(12, dtype=np.uint16) * 300).reshape(3, 4)
    np.testing.assert_array_equal(convert.image_array(convert.image_msg(depth, "16UC1", "cam", rospy.Time(0))), depth)
    rgb = np.arange(36, dtype=np.uint8).reshape(3, 4, 3)
    np.testing.assert_array_equal(convert.image_array(convert.image_msg(rgb, "rgb8", "cam", rospy.Time(0))), rgb)
    k = cell.camera.intrinsics
    assert convert.intrinsics(convert.camera_info(k, "cam", rospy.Time(0))) == k
    kps = np.full((18, 3), -1.0)
    kps[2], kps[4] = (100, 200, 0.9), (150, 260, 0.8)
    from modalities.keypoints import Pose2D

    back = convert.opendr_pose(convert.opendr_pose_msg(Pose2D(layout("openpose18"), kps), rospy.Time(0), "cam"))
    assert back.keypoints[2].tolist() == [100, 200, 1.0] and back.keypoints[0][2] == 0.0


def test_an_unsure_snap_result_stays_unsure_through_the_action_and_a_follow_up_keeps_its_candidates(cell):
    """An unsure answer that came back sure would move the robot on doubt."""
    from app.ros import convert
    from skills.snap.goal import SnapGoal, SnapResult, TargetType
    from skills.snap.posterior import Belief

    classes = list(cell.classes)
    posterior = (Belief("bb1", 0.55, (0.38, 0.3), "big_bolt"), Belief("bb2", 0.44, (0.42, 0.3), "big_bolt"))
    mount = cell.robot.base_from_workplane
    result = SnapResult("bb1", TargetType.OBJECT, "big_bolt", (0.38, 0.3, 0.0), False, 0.55, "gesture_object",
                        posterior=posterior, unsure=True, reason="gesture, right arm, 15 samples")  # fmt: skip
    msg = convert.snap_result_msg(result, classes, cell.robot.base_frame, mount, rospy.Time(0))
    assert msg.target_pose.header.frame_id == cell.robot.base_frame
    assert convert.vec3(msg.target_pose.pose.pose) == pytest.approx(tuple(mount.apply([0.38, 0.3, 0.0])))  # base frame
    back = convert.snap_result(msg, TargetType.OBJECT, "gesture_object", classes, _frames(cell).workplane_from)
    assert back.p_workplane == pytest.approx((0.38, 0.3, 0.0))
    assert back.unsure and back.reason == result.reason
    assert [(b.id, b.class_id) for b in back.posterior] == [("bb1", "big_bolt"), ("bb2", "big_bolt")]
    assert [round(b.p, 4) for b in back.posterior] == [0.55, 0.44] and back.posterior[1].xy == (0.42, 0.3)
    goal = SnapGoal(TargetType.OBJECT, among=("bb1", "bb2"))
    assert convert.snap_goal(convert.snap_goal_msg(goal, classes), classes).among == ("bb1", "bb2")
    first = SnapGoal(TargetType.OBJECT, outside_areas=True)
    assert convert.snap_goal(convert.snap_goal_msg(first, classes), classes).outside_areas
    assert convert.snap_goal(convert.snap_goal_msg(SnapGoal(TargetType.OBJECT), classes), classes).among is None


def test_the_gesturing_node_turns_opendr_poses_and_depth_into_pointers(cell, roscore, tmp_path):
    from geometry_msgs.msg import PointStamped
    from pointing_cell_msgs.msg import OpenDRPose2D
    from sensor_msgs.msg import CameraInfo, Image

    from app.ros import convert
    from app.sim.camera import SimulatedCamera
    from app.sim.operator import skeleton
    from modalities.keypoints import layout
    from modalities.workplane import Workplane

    m = cell.camera
    Workplane.from_corners(m.camera_from_workplane.apply(cell.board.corners_workplane)).save(tmp_path / "wp.yaml")
    node = _start(roscore, "gesture", "--workplane", str(tmp_path / "wp.yaml"), "--poses")
    got: list = []
    sub = rospy.Subscriber("/gesture_pointer/right_pointer", PointStamped, got.append)
    info = rospy.Publisher("/st_cam/aligned_depth_to_color/camera_info", CameraInfo, queue_size=2, latch=True)
    depth_pub = rospy.Publisher("/st_cam/aligned_depth_to_color/image_raw", Image, queue_size=2, latch=True)
    poses = rospy.Publisher("/opendr/poses", OpenDRPose2D, queue_size=10)
    camera = SimulatedCamera(m.intrinsics, m.camera_from_workplane, m.depth_scale_m)
    target = (0.30, 0.25)
    joints = skeleton(cell.operator, {"right": target})
    depth = camera.render_depth(joints)
    pose = camera.keypoints(joints, layout("openpose18"))
    try:
        deadline = time.monotonic() + 60
        while not got and time.monotonic() < deadline:
            now = rospy.Time.now()
            info.publish(convert.camera_info(m.intrinsics, m.frame, now))
            depth_pub.publish(convert.image_msg(depth.data, "16UC1", m.frame, now))
            poses.publish(convert.opendr_pose_msg(pose, now, m.frame))
            time.sleep(1 / 30)
        assert got, "no pointer published"
        p = got[-1]
        assert p.header.frame_id == "workplane"
        assert math.hypot(p.point.x - target[0], p.point.y - target[1]) < 0.01
    finally:
        for topic in (sub, info, depth_pub, poses):  # latched camera topics must not outlive the test
            topic.unregister()
        node.terminate()
        node.wait(timeout=30)


def test_the_gesturing_node_publishes_only_the_operators_pointers_and_everyone_on_people(cell, roscore, tmp_path):
    import dataclasses as dc

    from geometry_msgs.msg import PointStamped
    from pointing_cell_msgs.msg import OpenDRPose2D, PersonPointerArray
    from sensor_msgs.msg import CameraInfo, Image

    from app.ros import convert
    from app.sim.camera import SimulatedCamera
    from app.sim.operator import skeleton
    from modalities.keypoints import layout
    from modalities.workplane import Workplane

    m = cell.camera
    Workplane.from_corners(m.camera_from_workplane.apply(cell.board.corners_workplane)).save(tmp_path / "wp.yaml")
    node = _start(roscore, "gesture", "--workplane", str(tmp_path / "wp.yaml"), "--poses")
    pointers: list = []
    people: list = []
    subs = [rospy.Subscriber("/gesture_pointer/right_pointer", PointStamped, pointers.append),
            rospy.Subscriber("/gesture_pointer/people", PersonPointerArray, people.append)]  # fmt: skip
    info = rospy.Publisher("/st_cam/aligned_depth_to_color/camera_info", CameraInfo, queue_size=2, latch=True)
    depth_pub = rospy.Publisher("/st_cam/aligned_depth_to_color/image_raw", Image, queue_size=2, latch=True)
    poses = rospy.Publisher("/opendr/poses", OpenDRPose2D, queue_size=10)
    camera = SimulatedCamera(m.intrinsics, m.camera_from_workplane, m.depth_scale_m)
    mine, theirs = (0.30, 0.25), (0.60, 0.15)
    operator = skeleton(cell.operator, {"right": mine})
    bystander = skeleton(dc.replace(cell.operator, position=(0.80, 0.95)), {"right": theirs})
    depth = camera.render_depth({**operator, **{f"b_{k}": v for k, v in bystander.items()}})
    kl = layout("openpose18")
    frames = [camera.keypoints(operator, kl, person_id=0), camera.keypoints(bystander, kl, person_id=1)]
    try:
        deadline = time.monotonic() + 60
        while (len(pointers) < 5 or len({p.person_id for a in people for p in a.pointers}) < 2) and (
            time.monotonic() < deadline
        ):
            now = rospy.Time.now()
            info.publish(convert.camera_info(m.intrinsics, m.frame, now))
            depth_pub.publish(convert.image_msg(depth.data, "16UC1", m.frame, now))
            for pose in frames:  # OpenDR: one message per person
                poses.publish(convert.opendr_pose_msg(pose, now, m.frame))
            time.sleep(1 / 30)
        assert pointers, "no pointer published"
        assert all(math.hypot(p.point.x - mine[0], p.point.y - mine[1]) < 0.01 for p in pointers)
        seen = {(p.person_id, p.operator): (p.point.x, p.point.y) for a in people for p in a.pointers}
        assert (0, True) in seen and (1, False) in seen and (0, False) not in seen and (1, True) not in seen
        assert math.hypot(seen[(1, False)][0] - theirs[0], seen[(1, False)][1] - theirs[1]) < 0.01
    finally:
        for topic in (*subs, info, depth_pub, poses):  # latched camera topics must not outlive the test
            topic.unregister()
        node.terminate()
        node.wait(timeout=30)


def test_the_gesturing_node_can_read_a_camera_itself_and_publish_its_topics(cell, roscore, tmp_path):
    import numpy as np
    from sensor_msgs.msg import Image

    from modalities.cameras import RgbdFrame
    from modalities.cameras.folder import FolderRecorder
    from modalities.geometry.depth import DepthImage
    from modalities.workplane import Workplane

    m = cell.camera
    Workplane.from_corners(m.camera_from_workplane.apply(cell.board.corners_workplane)).save(tmp_path / "wp.yaml")
    recorder = FolderRecorder(tmp_path / "rec", m.intrinsics, 0.001)
    for i in range(60):
        color = np.full((m.intrinsics.height, m.intrinsics.width, 3), i, np.uint8)
        recorder.write(RgbdFrame(i / 30, color, DepthImage(np.full(color.shape[:2], 1500, np.uint16), 0.001)))
    recorder.close()
    got: list = []
    sub = rospy.Subscriber("/st_cam/aligned_depth_to_color/image_raw", Image, got.append)
    node = _start(
        roscore, "gesture", "--workplane", str(tmp_path / "wp.yaml"), "--camera", f"folder:{tmp_path / 'rec'}"
    )
    try:
        deadline = time.monotonic() + 60
        while not got and time.monotonic() < deadline:
            time.sleep(0.1)
        assert got, "no depth image published"
        assert (got[0].width, got[0].height, got[0].encoding) == (m.intrinsics.width, m.intrinsics.height, "16UC1")
    finally:
        sub.unregister()
        node.terminate()
        node.wait(timeout=30)


def test_the_decision_nodes_voice_publishes_and_can_speak_locally_too():
    from app.ros.nodes import BothVoices, TopicVoice
    from skills.clock import ManualClock

    class Publisher:
        def __init__(self):
            self.sent = []

        def publish(self, msg):
            self.sent.append(msg.data)

    clock, publisher = ManualClock(), Publisher()
    local = TopicVoice(Publisher(), clock)  # any voice: here one more topic
    voice = BothVoices(TopicVoice(publisher, clock), local)
    voice.start("Picked the big bolt.")
    assert publisher.sent == ["Picked the big bolt."] and local.publisher.sent == ["Picked the big bolt."]
    assert voice.speaking()
    clock.advance(5.0)
    assert not voice.speaking()
    voice.start("Stop received. Task aborted.")
    voice.interrupt()
    assert not voice.speaking()


def test_a_node_without_a_master_says_so_in_one_line_and_exits_2():
    env = {**os.environ, "ROS_MASTER_URI": f"http://localhost:{_free_port()}"}
    result = subprocess.run([sys.executable, "-m", "app", "ros", "snap", "--wait", "2"], cwd=ROOT, env=env,
                            capture_output=True, text=True, timeout=60)  # fmt: skip
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert "waiting up to 2 s for the ROS master" in lines[0] and "Traceback" not in result.stderr
    assert lines[-1].startswith("error: ROS master http://localhost:") and "is roscore running?" in lines[-1]


def test_only_the_decision_node_records_and_a_restarted_one_writes_a_new_file(tmp_path):
    from app.ros.nodes import _unused

    env = {**os.environ, "ROS_MASTER_URI": f"http://localhost:{_free_port()}"}
    result = subprocess.run([sys.executable, "-m", "app", "ros", "snap", "--record", str(tmp_path / "s.mcap")],
                            cwd=ROOT, env=env, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert result.returncode == 2 and result.stderr.strip().splitlines() == [
        "error: --record: only the decision node records a session, not snap"]  # fmt: skip
    first = tmp_path / "d.mcap"
    assert _unused(first) == first
    first.write_bytes(b"recorded")
    assert _unused(first) == tmp_path / "d-2.mcap" and first.read_bytes() == b"recorded"


def test_a_node_started_before_its_master_waits_for_it_and_one_whose_master_restarts_ends_to_be_restarted(cell):
    from app.ros.master import RESTART_EXIT

    port = _free_port()
    env = {**os.environ, "ROS_MASTER_URI": f"http://localhost:{port}", "ROS_HOME": str(ROOT / ".venv" / "ros-home")}
    node = subprocess.Popen([sys.executable, "-m", "app", "ros", "robot"], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip
    cores = []
    try:
        time.sleep(2.0)
        assert node.poll() is None  # waiting for the master, not failed
        cores.append(subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))  # fmt: skip
        import rosgraph

        master = rosgraph.Master("/test_watch", master_uri=env["ROS_MASTER_URI"])
        deadline = time.monotonic() + 60
        while not _registered(master, "/sim_robot"):
            assert time.monotonic() < deadline and node.poll() is None, "the robot node never registered"
            time.sleep(0.3)
        cores[0].terminate()
        cores[0].wait(timeout=30)
        cores.append(subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))  # fmt: skip
        assert node.wait(timeout=60) == RESTART_EXIT, node.stderr.read() if node.stderr else ""
    finally:
        if node.poll() is None:
            node.kill()
        for core in cores:
            if core.poll() is None:
                core.terminate()
                core.wait(timeout=30)


def _registered(master, name):
    try:
        return name in master.getSystemState()[0][0][1] or any(name in n for _, n in master.getSystemState()[0])
    except Exception:
        return False


def test_what_the_robot_holds_comes_from_the_robot_after_its_node_restarts(cell, roscore):
    from app.ros.robot_client import ActionRobot
    from skills.robot import SkillStatus

    start = [sys.executable, "-m", "app", "ros", "robot"]
    node = subprocess.Popen(start, cwd=ROOT, env=roscore, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        robot = ActionRobot(cell.classes, _frames(cell))
        robot.connect(wait_s=30)
        robot.pick(_selected(cell, "sb2"))
        assert _wait(robot) is SkillStatus.SUCCEEDED and robot.state.holding == "sb2"
        node.terminate()
        node.wait(timeout=30)
        node = subprocess.Popen(start, cwd=ROOT, env=roscore, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        robot.connect(wait_s=30)
        deadline = time.monotonic() + 20
        while robot.state.holding is not None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert robot.state.holding is None  # the restarted robot holds nothing, and says so
        robot.pick(_selected(cell, "sb3"))  # so a pick is sent, not refused as "already holding"
        assert _wait(robot) is SkillStatus.SUCCEEDED and robot.state.holding == "sb3"
    finally:
        node.terminate()
        node.wait(timeout=30)


@pytest.mark.parametrize("ros_cell", [PICK_WITHOUT_POINTING], indirect=True)
def test_garbage_on_speech_transcript_is_answered_shortly_and_the_decision_node_stays_up(ros_cell):
    from std_msgs.msg import String

    nodes, said = ros_cell
    assert _heard(said, "Which item should be picked?", 60), said
    pub = rospy.Publisher("speech_transcript", String, queue_size=10)
    deadline = time.monotonic() + 10
    while pub.get_num_connections() == 0 and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(0.5)
    pub.publish(String(data="\x00\x01 ünïcödé " + "lorem ipsum " * 9000))  # 100 kB of nonsense
    assert _heard(said, "Sorry, I did not understand:", 30), said
    echo = next(s for s in said if s.startswith("Sorry, I did not understand:"))
    assert len(echo) < 120  # cut short: the voice is not busy for an hour
    pub.unregister()
    assert nodes["decision"].poll() is None


def test_a_node_whose_thread_never_returns_still_ends_after_shutdown_and_says_what_it_waited_for():
    hangs = ("import threading, time\nfrom app.ros import master\n"
             "def waits_for_ever():\n    threading.Event().wait()\n"
             "threading.Thread(target=waits_for_ever).start()\nmaster._end_within('test node', 0.5)\n")  # fmt: skip
    start = time.monotonic()
    done = subprocess.run([sys.executable, "-c", hangs], cwd=ROOT, capture_output=True, text=True, timeout=30)
    assert done.returncode == 0 and time.monotonic() - start < 20
    assert "test node: still running 0.5 s after shutdown; ending now" in done.stderr
    assert "waits_for_ever" in done.stderr  # the stack of the thread that did not return


def test_detections_go_out_in_the_cells_base_frame_by_its_name(roscore, cell):
    """The frame's name comes from the cell (``robot.base_frame``), not a constant; the cell
    works in the workplane frame, the wire is in the base frame, converted at the boundary."""
    import rospy

    from app.ros import convert
    from modalities.detection import Detection

    mount = cell.robot.base_from_workplane
    found = [Detection("big_bolt", "bb1", (0.2, 0.3, 0.02), 0.9, 3.0)]
    msg = convert.detections_msg(found, rospy.Time(0), "my_robot_base", mount)
    assert msg.header.frame_id == msg.detections[0].header.frame_id == "my_robot_base"
    p = msg.detections[0].position
    assert (p.x, p.y, p.z) == pytest.approx(tuple(mount.apply([0.2, 0.3, 0.02])))
    from app.ros.frames import CellFrames

    (back,) = convert.detections(msg, 3.0, CellFrames("my_robot_base", mount).workplane_from)
    assert (back.class_id, back.instance_id, back.p_workplane) == ("big_bolt", "bb1", pytest.approx((0.2, 0.3, 0.02)))


def test_a_node_takes_ros_remappings_on_its_command_line(roscore):
    """`python -m app ros NODE name:=value`: rospy's remappings and private names, as on any
    rospy node's command line (the node is renamed, its topic moved)."""
    import rosgraph

    node = _start(roscore, "snap", "/detections:=/cam1/detections", "__name:=snap_cam1")
    master = rosgraph.Master("/test_remaps", master_uri=roscore["ROS_MASTER_URI"])

    def subscribers(topic):
        return next((nodes for name, nodes in master.getSystemState()[1] if name == topic), [])

    try:
        deadline = time.monotonic() + 60
        while "/snap_cam1" not in subscribers("/cam1/detections"):
            assert time.monotonic() < deadline and node.poll() is None, node.stderr.read() if node.poll() else ""
            time.sleep(0.3)
        assert "/snap_cam1" not in subscribers("/detections")
    finally:
        _end(node)


def test_the_real_cell_launch_sees_objects_through_the_camera_and_picks_the_one_named(roscore, cell, tmp_path):
    """cell.launch as a real cell runs it (the gesturing node reading the sample session folder
    as its camera, the snap servers, the decision layer, the simulated robot), with the
    transcript on `speech_transcript`: the camera node's detector publishes `/detections`, and
    "pick the big bolt" picks the big bolt of the sample frames."""
    from pointing_cell_msgs.msg import DetectionArray, PickActionGoal
    from std_msgs.msg import String

    said: list[str] = []
    seen: list[set[str]] = []
    goals: list = []
    subs = [rospy.Subscriber("feedback_text", String, lambda m: said.append(m.data)),
            rospy.Subscriber("/detections", DetectionArray, lambda m: seen.append({d.class_id for d in m.detections})),
            rospy.Subscriber("/pick_action_server/goal", PickActionGoal, goals.append)]  # fmt: skip
    env = {**roscore, "ROS_PACKAGE_PATH": str(ROOT / ".venv" / "ros")}
    samples = ROOT / "config" / "samples"
    log = tmp_path / "launch.err"  # a file, not a pipe: nobody reads a pipe while the cell runs, and a full one blocks
    with log.open("w") as err:
        launch = subprocess.Popen(["roslaunch", "pointing_cell", "cell.launch",
                                   f"workplane:={samples / 'workplane.yaml'}", f"camera:=folder:{samples / 'session'}",
                                   "loop:=true", "speech:=false"],
                                  env=env, stdout=subprocess.DEVNULL, stderr=err, text=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not any("big_bolt" in s for s in seen):
            assert time.monotonic() < deadline and launch.poll() is None, (
                f"no big bolt on /detections ({len(seen)} messages); the launch said:\n{log.read_text()[-6000:]}"
            )
            time.sleep(0.2)
        import tf2_ros

        from modalities.workplane import Workplane

        frames = tf2_ros.Buffer()
        listener = tf2_ros.TransformListener(frames)  # noqa: F841 (it fills the buffer)
        base = frames.lookup_transform(cell.robot.base_frame, "workplane", rospy.Time(0), rospy.Duration(30))
        t = base.transform.translation
        assert (t.x, t.y, t.z) == pytest.approx(tuple(cell.robot.base_from_workplane.translation))
        camera = Workplane.load(samples / "workplane.yaml").camera_from_workplane.inverse()
        seen_from = frames.lookup_transform(
            "workplane",
            cell.camera.frame,  # one name (the recording's camera.yaml says the same)
            rospy.Time(0),
            rospy.Duration(30),
        )
        t = seen_from.transform.translation
        assert (t.x, t.y, t.z) == pytest.approx(tuple(camera.translation))  # the calibration's camera
        heard = rospy.Publisher("speech_transcript", String, queue_size=2)
        while heard.get_num_connections() < 1:  # the decision node (it passes what it parsed on to the snap servers)
            assert time.monotonic() < deadline and launch.poll() is None, "nobody listens on speech_transcript"
            time.sleep(0.2)
        heard.publish(String(data="pick the big bolt"))
        assert _heard(said, "Picked the big bolt.", 60), said
        assert [g.goal.target_class for g in goals] == ["big_bolt"]  # one pick, of what was named
    finally:
        for sub in subs:
            sub.unregister()
        launch.send_signal(signal.SIGINT)
        launch.wait(timeout=60)


def test_a_snap_client_whose_result_lags_its_state_waits_for_it(cell, roscore, monkeypatch):
    """actionlib may say SUCCEEDED before the result has arrived (a master restart showed it:
    the decision node crashed on None); the snap client then polls again, as the robot
    client does."""
    from actionlib_msgs.msg import GoalStatus

    from app.ros import convert, snap_actions
    from skills.snap.goal import SnapGoal, SnapResult, TargetType
    from skills.snap.server import SnapStatus

    class Lagging:
        def __init__(self):
            self.result = None

        def send_goal(self, goal, feedback_cb=None):
            pass

        def get_state(self):
            return GoalStatus.SUCCEEDED

        def get_result(self):
            return self.result

    mount = cell.robot.base_from_workplane
    server = snap_actions.ActionSnapServer("speech_object", list(cell.classes), _frames(cell))
    server.client = Lagging()
    monkeypatch.setattr(snap_actions, "action_server_alive", lambda client: True)
    server.send(SnapGoal(TargetType.OBJECT))
    assert server.poll() is SnapStatus.ACTIVE and server.result is None  # not yet: no crash, no guess
    answer = SnapResult("bb1", TargetType.OBJECT, "big_bolt", (0.2, 0.3, 0.0), False, 1.0, "speech_object")
    server.client.result = convert.snap_result_msg(answer, list(cell.classes), cell.robot.base_frame, mount,
                                                   rospy.Time(0))  # fmt: skip
    assert server.poll() is SnapStatus.SUCCEEDED
    assert server.result.target_id == "bb1" and server.result.p_workplane == pytest.approx((0.2, 0.3, 0.0))
