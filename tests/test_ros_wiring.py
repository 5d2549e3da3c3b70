"""The cell as an integrator wires it, on a real roscore: Debian's own tools on every custom
type, frames honoured (transformed through tf or refused), class names beside their ids, typed
transcripts asked back on low confidence, two namespaced cells on one master, a master
restart, a scenario's world on every node."""

import subprocess
import time
import warnings

import pytest

from .conftest import ROOT
from .ros_support import _end, _heard, _scenario, _start

pytestmark = [pytest.mark.ros, pytest.mark.slow]

rospy = pytest.importorskip("rospy", reason="Debian's ROS packages are not installed (make test installs them)")
pytest.importorskip("pointing_cell_msgs", reason="the cell's messages are not generated (python -m app ros-msgs)")

SETUP = ROOT / ".venv" / "ros" / "setup.sh"
SOURCE = ROOT / "app" / "ros" / "pointing_cell_msgs"
ACTION_MESSAGES = ("Action", "ActionGoal", "ActionResult", "ActionFeedback", "Goal", "Result", "Feedback")
PICK_THEN_PLACE = """
- {at: 0.0, say: pick}
- {at: 0.5, point: bb1, for: 2.0}
- {at: 7.0, say: place}
- {at: 7.5, point: right_area, for: 2.0}
"""
PICK_THE_SCREWDRIVER = """
- {at: 0.0, say: pick the screwdriver}
"""
NOTHING_SAID = """
- {at: 29.0, say: stop}
"""


def _tool(env, command, timeout=60):
    """``command`` in bash with the README's environment only (``. .venv/ros/setup.sh``):
    no ``PYTHONPATH`` or ``ROS_PACKAGE_PATH`` of the test's own."""
    clean = {k: v for k, v in env.items() if k not in ("PYTHONPATH", "ROS_PACKAGE_PATH")}
    return subprocess.run(["bash", "-c", f". {SETUP} && {command}"], env=clean, capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)  # fmt: skip


def test_debians_rosmsg_rostopic_and_rosbag_know_every_custom_type_with_the_readmes_environment(roscore, tmp_path):
    names = sorted(p.stem for p in (SOURCE / "msg").glob("*.msg"))
    names += [a.stem + suffix for a in sorted((SOURCE / "action").glob("*.action")) for suffix in ACTION_MESSAGES]
    shown = _tool(roscore, " && ".join(f"rosmsg show pointing_cell_msgs/{n} > /dev/null" for n in names))
    assert shown.returncode == 0, shown.stderr
    detection = _tool(roscore, "rosmsg show pointing_cell_msgs/Detection")
    assert "std_msgs/Header header" in detection.stdout and "geometry_msgs/Point position" in detection.stdout
    goal = _tool(roscore, "rosmsg show pointing_cell_msgs/PickGoal").stdout
    assert "geometry_msgs/PoseStamped pose" in goal and "string target_class" in goal

    node = _start(roscore, "sim_cell", "--scenario", str(_scenario(tmp_path / "s.yaml", NOTHING_SAID)))
    try:  # while it waits for a decision node, sim_cell shows the board: detections, its robot's state
        assert node.poll() is None, node.stderr.read()
        echoed = _tool(roscore, "rostopic echo -n1 /detections", timeout=90)
        assert echoed.returncode == 0 and "class_id:" in echoed.stdout and "frame_id:" in echoed.stdout, echoed.stderr
        info = _tool(roscore, "rostopic info /robot_state && rostopic info /pick_action_server/goal")
        assert "pointing_cell_msgs/RobotState" in info.stdout and "pointing_cell_msgs/PickActionGoal" in info.stdout
        bag = tmp_path / "cell.bag"
        recorded = _tool(roscore, f"rosbag record -O {bag} --duration=3 /detections /robot_state && rosbag info {bag}",
                         timeout=90)  # fmt: skip
        assert recorded.returncode == 0, recorded.stderr
        assert "pointing_cell_msgs/DetectionArray" in recorded.stdout
        assert "pointing_cell_msgs/RobotState" in recorded.stdout
    finally:
        _end(node)


def test_inputs_in_other_frames_go_through_tf_and_a_frame_nobody_knows_is_refused(roscore, cell):
    import tf2_ros
    from geometry_msgs.msg import Point, PointStamped

    from app.ros import convert
    from app.ros.frames import CellFrames, UnknownFrameError
    from modalities.geometry.transform import RigidTransform

    frames = CellFrames.of(cell.robot)  # the cell's frames, and a tf listener for the others
    table = RigidTransform.from_rpy((0.10, -0.05, 0.0), (0.0, 0.0, 0.0))  # workplane_from_table
    broadcaster = tf2_ros.StaticTransformBroadcaster()
    broadcaster.sendTransform(convert.transform_stamped(table, "workplane", "side_table", rospy.Time.now()))

    def stamped(frame, p):
        return convert.point_stamped(p, frame, rospy.Time.now())

    mount = cell.robot.base_from_workplane
    p_base = tuple(float(v) for v in mount.apply([0.3, 0.2, 0.0]))
    from_base = convert.gesture_point(stamped(cell.robot.base_frame, p_base), "right", 1.0, frames.workplane_from,
                                      mount)  # fmt: skip
    assert from_base.p_workplane == pytest.approx((0.3, 0.2, 0.0))  # the cell's mount, not taken as workplane
    deadline = time.monotonic() + 30
    while True:
        try:
            frames.workplane_from("side_table")
            break
        except UnknownFrameError:
            assert time.monotonic() < deadline, "tf never delivered the side table's transform"
            time.sleep(0.2)
    on_table = convert.gesture_point(stamped("side_table", (0.0, 0.0, 0.0)), "right", 1.0, frames.workplane_from,
                                     mount)  # fmt: skip
    assert on_table.p_workplane == pytest.approx((0.10, -0.05, 0.0))
    with pytest.raises(UnknownFrameError, match="'nowhere'"):
        convert.gesture_point(stamped("nowhere", (0.3, 0.2, 0.0)), "right", 1.0, frames.workplane_from, mount)
    unstamped = PointStamped(point=Point(0.3, 0.2, 0.0))  # "": the reference's convention, the workplane
    assert convert.gesture_point(unstamped, "left", 1.0, frames.workplane_from, mount).p_workplane == pytest.approx(
        (0.3, 0.2, 0.0)
    )


def test_a_goal_stamped_in_a_frame_nobody_knows_is_refused_and_the_robot_never_moves(roscore, cell):
    import actionlib
    from pointing_cell_msgs.msg import PickAction, PickGoal, RobotState

    from app.ros import convert

    node = _start(roscore, "robot")
    try:
        client = actionlib.SimpleActionClient("pick_action_server", PickAction)
        assert client.wait_for_server(rospy.Duration(60))
        states: list = []
        sub = rospy.Subscriber("robot_state", RobotState, states.append)
        big_bolt = cell.classes["big_bolt"]
        fields = {"target_id": list(cell.classes).index("big_bolt"), "target": "bb1", "target_class": "big_bolt",
                  "grasp_width": big_bolt.grasp_width_m, "grasp_force": big_bolt.grasp_force_n}  # fmt: skip
        client.send_goal(PickGoal(pose=convert.pose_stamped((0.3, 0.2, 0.0), "nowhere", rospy.Time.now()), **fields))
        assert client.wait_for_result(rospy.Duration(30))
        result = client.get_result()
        assert not result.success and result.failure == "REFUSED" and "nowhere" in client.get_goal_status_text()
        wrong_id = dict(fields, target_id=list(cell.classes).index("small_bolt"))  # another cell file's numbering
        p_base = tuple(float(v) for v in cell.robot.base_from_workplane.apply([0.2, 0.3, 0.0]))
        client.send_goal(PickGoal(pose=convert.pose_stamped(p_base, cell.robot.base_frame, rospy.Time.now()),
                                  **wrong_id))  # fmt: skip
        assert client.wait_for_result(rospy.Duration(30))
        assert client.get_result().failure == "REFUSED" and "disagree" in client.get_goal_status_text()
        time.sleep(0.5)
        sub.unregister()
        assert states and all(s.holding == "" for s in states)  # nothing was ever picked
    finally:
        _end(node)


def test_a_class_name_and_its_id_that_disagree_are_refused():
    from app.ros.convert import class_name

    classes = ["big_bolt", "small_bolt", "screwdriver"]
    assert class_name(classes, 1, "small_bolt") == "small_bolt"
    assert class_name(classes, 2, "") == "screwdriver"  # the reference sends the id alone
    assert class_name(classes, -1, "") is None
    assert class_name(classes, -1, "big_bolt") == "big_bolt"
    with pytest.raises(ValueError, match="disagree"):
        class_name(classes, 0, "small_bolt")
    with pytest.raises(ValueError, match="not in this node's cell file"):
        class_name(classes, 0, "hammer")


def _subscribe_feedback(topic):
    from std_msgs.msg import String

    said: list[str] = []
    return said, rospy.Subscriber(topic, String, lambda m: said.append(m.data))


def test_a_transcript_heard_unsure_is_asked_back_and_a_plain_one_from_the_reference_is_not(roscore, tmp_path):
    from pointing_cell_msgs.msg import Transcript, TreeSnapshot
    from std_msgs.msg import String

    from app.ros import convert

    said, sub = _subscribe_feedback("feedback_text")
    trees: list = []
    tree_sub = rospy.Subscriber("decision/tree", TreeSnapshot, trees.append)
    nodes = [_start(roscore, "sim_cell", "--scenario", str(_scenario(tmp_path / "s.yaml", NOTHING_SAID))),
             _start(roscore, "snap"), _start(roscore, "decision")]  # fmt: skip
    try:
        typed = rospy.Publisher("speech/transcript", Transcript, queue_size=2)
        plain = rospy.Publisher("speech_transcript", String, queue_size=2)
        deadline = time.monotonic() + 90
        while typed.get_num_connections() < 1 or plain.get_num_connections() < 1 or not trees:
            assert time.monotonic() < deadline and all(n.poll() is None for n in nodes), "the decision node is not up"
            time.sleep(0.2)
        typed.publish(convert.transcript_msg("pick the screwdriver", 0.2, False, rospy.Time.now()))
        assert _heard(said, "Pick the screwdriver?", 30), said  # confirmed before any motion
        typed.publish(convert.transcript_msg("no", 0.9, False, rospy.Time.now()))
        time.sleep(2.0)
        assert not any("Picking" in s for s in said), said
        plain.publish(String(data="pick the screwdriver"))  # the reference's recogniser: sure
        assert _heard(said, "Picked the screwdriver.", 60), said
        assert said.count("Pick the screwdriver?") == 1
        last = trees[-1]
        assert last.tick > 0 and last.status in ("RUNNING", "SUCCESS", "FAILURE") and last.text and last.nodes_json
    finally:
        sub.unregister()
        tree_sub.unregister()
        for node in nodes:
            _end(node)


def _topics_of(env, prefix):
    """Every topic a node named ``prefix...`` publishes or subscribes to."""
    import rosgraph

    publishers, subscribers, _ = rosgraph.Master("/wiring_test", master_uri=env["ROS_MASTER_URI"]).getSystemState()
    return {topic for topic, nodes in [*publishers, *subscribers] if any(n.startswith(prefix) for n in nodes)}


def test_two_namespaced_cells_on_one_master_never_hear_each_other(roscore, tmp_path):
    said1, sub1 = _subscribe_feedback("/cell1/feedback_text")
    said2, sub2 = _subscribe_feedback("/cell2/feedback_text")
    nodes = []
    for ns, script in (("cell1", PICK_THEN_PLACE), ("cell2", PICK_THE_SCREWDRIVER)):
        env = {**roscore, "ROS_NAMESPACE": ns}
        scenario = str(_scenario(tmp_path / f"{ns}.yaml", script))
        nodes += [_start(env, "sim_cell", "--scenario", scenario), _start(env, "snap", "--scenario", scenario),
                  _start(env, "decision", "--scenario", scenario)]  # fmt: skip
    try:
        assert _heard(said1, "Placed the big bolt in the right area.", 120), said1
        assert _heard(said2, "Picked the screwdriver.", 60), said2
        assert not any(s.startswith(("Picking the screwdriver", "Picked the screwdriver")) for s in said1), said1
        assert not any(s.startswith(("Picking the big bolt", "Picked the big bolt", "Placed")) for s in said2), said2
        for ns in ("/cell1/", "/cell2/"):  # every name the cell's nodes use is in its namespace, but tf's and the log
            outside = {t for t in _topics_of(roscore, ns) if not t.startswith(ns)}
            assert outside <= {"/rosout", "/tf", "/tf_static"}, (ns, outside)
    finally:
        sub1.unregister()
        sub2.unregister()
        for node in nodes:
            _end(node)


def test_a_master_restart_ends_every_node_cleanly_and_the_scenario_is_not_replayed(tmp_path):
    from app.ros.bench import Master

    master = Master()  # a master of its own: this test restarts it
    master.start()
    scenario = str(_scenario(tmp_path / "s.yaml", PICK_THEN_PLACE))
    nodes = {"sim_cell": master.node("sim_cell", "--scenario", scenario), "snap": master.node("snap"),
             "decision": master.node("decision")}  # fmt: skip
    try:
        deadline = time.monotonic() + 90
        while not master.registered("/sim_cell", "/decision", "/snap"):
            assert time.monotonic() < deadline, "the nodes never registered"
            time.sleep(0.3)
        time.sleep(3.0)  # the scenario under way
        master.stop()
        master.start()
        codes = {name: node.wait(timeout=60) for name, node in nodes.items()}
        errors = {name: node.stderr.read() for name, node in nodes.items()}
        assert codes == {"sim_cell": 0, "snap": 75, "decision": 75}, (codes, errors)
        crashed = {name: e[e.index("Traceback") :][:3000] for name, e in errors.items() if "Traceback" in e}
        assert not crashed, crashed
        assert "not replayed" in errors["sim_cell"]
    finally:
        for node in nodes.values():
            if node.poll() is None:
                node.kill()
        master.stop()


def test_the_simulated_panda_is_on_tf_through_robot_state_publisher_where_pybullet_puts_it(roscore, tmp_path):
    # robot_state_publisher (KDL) reads the node's robot_description and joint_states; pybullet,
    # loading the same URDF on its own, places the hand from the same joints: the two agree
    import re
    from pathlib import Path

    import numpy as np
    import pybullet
    import tf2_ros
    from sensor_msgs.msg import JointState

    from app.sim import panda

    node = _start(roscore, "robot")
    launch = tmp_path / "rsp.launch"  # started by roslaunch, as the cell's launch files start it
    launch.write_text(
        '<launch><node pkg="robot_state_publisher" type="robot_state_publisher" name="rsp" '
        'respawn="true" respawn_delay="1"/></launch>'
    )  # respawned, as the launch files start it
    log = tmp_path / "rsp.err"  # a file, not a pipe: a full pipe nobody reads blocks the nodes writing to it
    with log.open("w") as err:
        publisher = subprocess.Popen(["roslaunch", str(launch)], env=roscore, stdout=subprocess.DEVNULL, stderr=err,
                                     text=True)  # fmt: skip
    try:
        states: list = []
        sub = rospy.Subscriber("joint_states", JointState, states.append)
        tf = tf2_ros.Buffer()
        tf.listener = tf2_ros.TransformListener(tf)
        try:
            hand = tf.lookup_transform("panda_link0", "panda_hand", rospy.Time(0), rospy.Duration(60)).transform
        except tf2_ros.LookupException:
            publisher.terminate()
            publisher.wait(timeout=30)
            pytest.fail(f"no tf from robot_state_publisher: {log.read_text()[-3000:]}")
        sub.unregister()
        description = rospy.get_param("robot_description")
        meshes = re.findall(r'filename="file://([^"]+)"', description)
        assert meshes and all(Path(m).is_file() for m in meshes), "RViz finds every mesh"
        last = states[-1]
        assert last.name == [*(f"panda_joint{i}" for i in range(1, 8)), "panda_finger_joint1", "panda_finger_joint2"]
        client = pybullet.connect(pybullet.DIRECT)
        body = pybullet.loadURDF(panda.urdf(), useFixedBase=True, physicsClientId=client)
        index = {pybullet.getJointInfo(body, j, physicsClientId=client)[1].decode(): j
                 for j in range(pybullet.getNumJoints(body, physicsClientId=client))}  # fmt: skip
        for name, q in zip(last.name, last.position, strict=True):
            pybullet.resetJointState(body, index[name], q, physicsClientId=client)
        expected = pybullet.getLinkState(body, index["panda_hand_joint"], computeForwardKinematics=True,
                                         physicsClientId=client)[4]  # fmt: skip
        pybullet.disconnect(client)
        got = (hand.translation.x, hand.translation.y, hand.translation.z)
        assert np.allclose(got, expected, atol=1e-3), (got, expected)
        assert np.allclose(last.position[:7], panda.READY, atol=1e-2), "at rest, the ready pose"
    finally:
        publisher.terminate()
        publisher.wait(timeout=30)
        _end(node)


def test_a_cell_whose_base_frame_is_not_the_urdfs_root_ties_the_two_on_tf(roscore, tmp_path):
    import tf2_ros

    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text((ROOT / "config" / "cell.yaml").read_text().replace("base_frame: panda_link0",
                                                                            "base_frame: cell_base"))  # fmt: skip
    node = _start(roscore, "robot", "--cell", str(cell_file))
    try:
        tf = tf2_ros.Buffer()
        tf.listener = tf2_ros.TransformListener(tf)
        t = tf.lookup_transform("cell_base", "panda_link0", rospy.Time(0), rospy.Duration(60)).transform
        assert (t.translation.x, t.translation.y, t.translation.z) == (0.0, 0.0, 0.0)
        assert (t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w) == (0.0, 0.0, 0.0, 1.0)
    finally:
        _end(node)


def test_a_callback_that_publishes_as_rospy_shuts_down_ends_quietly_and_any_other_time_it_raises(monkeypatch):
    # sim_cell's operator answers a question from inside the subscription's callback; a
    # question that arrives as the master restarts met a closed topic and printed a traceback
    from app.ros import master

    callbacks = []
    monkeypatch.setattr(rospy, "Subscriber", lambda topic, msg_type, callback, **kw: callbacks.append(callback))

    def answers(msg):
        raise rospy.ROSException("publish() to a closed topic")

    master.subscribe("cell/question", object, answers, queue_size=10)
    (callback,) = callbacks
    monkeypatch.setattr(rospy.core, "_in_shutdown", True)
    callback("a question")  # rospy is shutting down: part of ending, nothing raised
    monkeypatch.setattr(rospy.core, "_in_shutdown", False)
    with pytest.raises(rospy.ROSException, match="closed topic"):
        callback("a question")  # while rospy runs the error is raised, and rospy logs it


def test_every_subscription_of_the_cells_nodes_goes_through_the_quiet_one():
    direct = [str(p.relative_to(ROOT)) for p in (ROOT / "app" / "ros").glob("*.py")
              if p.name not in ("master.py", "bench.py") and "rospy.Subscriber(" in p.read_text()]  # fmt: skip
    assert not direct, f"these subscribe with rospy.Subscriber directly: {direct}"


def test_the_sim_launch_file_without_a_scenario_is_one_line_at_launch(roscore):
    env = {**roscore, "ROS_PACKAGE_PATH": str(ROOT / ".venv" / "ros")}
    result = subprocess.run(["roslaunch", "pointing_cell", "sim_cell.launch"], env=env, capture_output=True,
                            text=True, timeout=60)  # fmt: skip
    assert result.returncode != 0
    assert "requires the 'scenario' arg to be set" in result.stdout + result.stderr


def test_a_node_on_another_world_than_the_scenario_is_refused_before_it_starts(roscore, tmp_path):
    """T2's world has areas the default cell does not: a decision node on the default cell
    would place a bolt where the scenario has no area."""
    t2 = ROOT / "tests" / "scenarios" / "t2_group_right.yaml"
    nodes = {"snap": _start(roscore, "snap", "--scenario", str(t2)), "decision": _start(roscore, "decision"),
             "sim_cell": _start(roscore, "sim_cell", "--scenario", str(t2))}  # fmt: skip
    try:
        assert nodes["sim_cell"].wait(timeout=120) == 2
        err = nodes["sim_cell"].stderr.read()
        assert "/decision works on another world" in err and "--scenario" in err and "Traceback" not in err
    finally:
        for node in nodes.values():
            _end(node)


def _interpolated(value, host):
    """A compose value as compose gives it: ``${NAME:-default}`` from ``host``, ``$$`` a ``$``."""
    import re

    if value is None:
        return None
    out = re.sub(r"\$\{(\w+):-([^}]*)\}", lambda m: host.get(m.group(1)) or m.group(2), str(value))
    return out.replace("$$", "$")


def test_the_compose_files_hardware_profile_runs_on_a_folder_camera_and_wav_speech_and_picks(roscore, tmp_path):
    """The services of the default, ``hardware`` and ``robot`` profiles, each command run as
    compose runs it (its environment interpolated from the host's, ``/cell`` the checkout), on
    the master ``ROS_MASTER_URI`` names: no device, a recorded camera, recorded speech."""
    import yaml
    from pointing_cell_msgs.msg import DetectionArray, PickActionGoal

    compose = yaml.safe_load((ROOT / "docker" / "compose.yaml").read_text())
    samples = ROOT / "config" / "samples"
    host = {"ROS_MASTER_URI": roscore["ROS_MASTER_URI"], "CAMERA": f"folder:{samples / 'session'}",
            "GESTURE_OPTIONS": "--loop", "WAV": str(samples / "voice" / "pick_the_big_bolt.wav")}  # fmt: skip
    wanted = {"snap", "decision", "perception", "speech", "robot"}
    assert wanted <= set(compose["services"]), sorted(compose["services"])
    said, sub = _subscribe_feedback("feedback_text")
    goals: list = []
    goal_sub = rospy.Subscriber("pick_action_server/goal", PickActionGoal, goals.append)
    seen: list = []
    seen_sub = rospy.Subscriber("detections", DetectionArray, lambda m: seen.append(len(m.detections)))
    nodes = {}
    logs = {name: tmp_path / f"{name}.err" for name in wanted}  # files, not pipes: nobody reads a pipe while they run

    def said_so():
        return {n: (p.poll(), logs[n].read_text()[-2000:]) for n, p in nodes.items()}

    try:
        for name in sorted(wanted, key=lambda n: (n == "speech", n)):
            if name == "speech":  # the operator speaks once the camera node sees the board (on a busy machine its
                deadline = time.monotonic() + 180  # models took longer to load than the 20 s a selection waits)
                while not any(seen) and time.monotonic() < deadline and all(p.poll() is None for p in nodes.values()):
                    time.sleep(0.1)
                assert any(seen), ("the camera node saw nothing", said_so())
            service = compose["services"][name]
            assert set(service.get("profiles", [])) <= {"hardware", "robot"}, (name, service.get("profiles"))
            env = {**roscore}
            for key, value in service["environment"].items():
                if (got := _interpolated(value, host)) not in (None, ""):
                    env[key] = got
                elif value is None and key in host:
                    env[key] = host[key]
            env.pop("ROS_PACKAGE_PATH", None)
            shell, flag, command = service["command"]
            command = _interpolated(command, host).replace("/cell/workplane.yaml", str(samples / "workplane.yaml"))
            with logs[name].open("w") as err:
                nodes[name] = subprocess.Popen([shell, flag, command], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                                               stderr=err, text=True)  # fmt: skip
        assert _heard(said, "Picked the big bolt.", 180), (said, said_so())
        assert [g.goal.target_class for g in goals] == ["big_bolt"]
    finally:
        sub.unregister()
        goal_sub.unregister()
        seen_sub.unregister()
        for name, node in nodes.items():
            _end(node)
            if "after shutdown; ending now" in logs[name].read_text():  # as _end says of a node whose stderr it reads
                warnings.warn(f"{name} hung in its shutdown and was ended by its watchdog:\n"
                              f"{logs[name].read_text()[-8000:]}", stacklevel=1)  # fmt: skip


def test_a_question_whose_answers_and_ids_do_not_pair_is_not_a_question():
    from pointing_cell_msgs.msg import Question

    from app.ros.convert import question, question_msg

    fields = {"text": "The left or the right big bolt?", "by": "side", "options": {"left": "bb2", "right": "bb1"}}
    msg = question_msg(fields, 0)
    assert question(msg) == ("side", {"left": "bb2", "right": "bb1"})
    with pytest.raises(ValueError, match="2 answers for 1 ids"):
        question(Question(text="?", kind="side", answers=["left", "right"], ids=["bb2"]))


def test_a_snap_answer_this_node_cannot_read_aborts_the_selection_and_nothing_moves(cell, roscore, monkeypatch):
    """An answer in a frame nobody knows, or numbering its class as another cell file does,
    is refused: the selection aborts with the reason, no target comes out of it."""
    from actionlib_msgs.msg import GoalStatus

    from app.ros import convert, snap_actions
    from skills.snap.goal import SnapGoal, SnapResult, TargetType
    from skills.snap.server import SnapStatus

    classes = list(cell.classes)
    answer = SnapResult("bb1", TargetType.OBJECT, "big_bolt", (0.2, 0.3, 0.0), False, 1.0, "speech_object")
    in_nowhere = convert.snap_result_msg(answer, classes, "nowhere", cell.robot.base_from_workplane, rospy.Time(0))
    renumbered = convert.snap_result_msg(answer, classes, cell.robot.base_frame, cell.robot.base_from_workplane,
                                         rospy.Time(0))  # fmt: skip
    renumbered.target_id = classes.index("small_bolt")

    class Answered:
        def __init__(self, result):
            self.result = result

        def send_goal(self, goal, feedback_cb=None):
            pass

        def get_state(self):
            return GoalStatus.SUCCEEDED

        def get_result(self):
            return self.result

    from app.ros.frames import CellFrames

    monkeypatch.setattr(snap_actions, "action_server_alive", lambda client: True)
    for msg, why in ((in_nowhere, "'nowhere'"), (renumbered, "disagree")):
        server = snap_actions.ActionSnapServer("speech_object", classes, CellFrames.of(cell.robot, tf=False))
        server.client = Answered(msg)
        server.send(SnapGoal(TargetType.OBJECT))
        assert server.poll() is SnapStatus.ABORTED and server.result is None
        assert "refused" in server.failure.reason and why in server.failure.reason


def test_a_workplane_calibrated_in_another_camera_frame_is_refused_in_one_line(tmp_path):
    """One camera, one name: a workplane calibrated as another frame would place the camera
    under a name nothing else uses."""
    import sys

    text = (ROOT / "config" / "samples" / "workplane.yaml").read_text()
    other = tmp_path / "workplane.yaml"
    other.write_text(text.replace("st_cam_color_optical_frame", "my_camera_frame"))
    result = subprocess.run([sys.executable, "-m", "app", "ros", "gesture", "--workplane", str(other)], cwd=ROOT,
                            capture_output=True, text=True, timeout=120)  # fmt: skip
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "camera_frame" in lines[0] and "'my_camera_frame'" in lines[0], result.stderr


def test_asking_a_master_that_takes_the_request_and_never_answers_gives_up():
    """The watch of a node asks its master for /run_id every second: a master being stopped
    took a request and never answered it, the watch hung, and the node never ended after the
    restart (bench ros-restarts, run 5 of 10). It gives up after ASK_MASTER_S: not there."""
    import socket
    import threading

    from app.ros import master

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    taken = []
    threading.Thread(target=lambda: taken.append(server.accept()), daemon=True).start()  # accepts, never answers
    answer = []
    asking = threading.Thread(target=lambda: answer.append(master._run_id(f"http://127.0.0.1:{server.getsockname()[1]}/")),
                              daemon=True)  # fmt: skip
    asking.start()
    asking.join(timeout=master.ASK_MASTER_S + 30)
    server.close()
    assert taken, "the request was not even taken"
    assert not asking.is_alive() and answer == [None]


def test_a_node_ends_only_once_the_frame_in_its_models_is_done_and_starts_no_other():
    """A model's native threads still running when the process exits abort it (-6): the
    gesturing node's end waits for the frame under way (NativeWork.close), and a frame that
    comes later is not started."""
    import threading

    from app.ros.master import NativeWork

    native, done, started = NativeWork(), threading.Event(), threading.Event()

    def frame():
        with native.work() as go:
            assert go
            started.set()
            time.sleep(0.5)  # the models at work
            done.set()

    worker = threading.Thread(target=frame)
    worker.start()
    assert started.wait(10)
    assert native.close(within_s=30) and done.is_set()  # it waited for the frame
    with native.work() as go:
        assert not go  # and no frame starts after the end
    worker.join()
    busy = NativeWork()
    with busy.work():
        assert not busy.close(within_s=0.2)  # a frame that does not end in time: said, not waited for ever


@pytest.mark.parametrize(("reply", "run_id"), [([1, "", "a1b2"], "a1b2"),
                                               ([-1, "Parameter [/run_id] is not set", 0], None)])  # fmt: skip
def test_a_masters_run_id_is_read_from_its_reply_and_a_master_without_one_is_not_there(reply, run_id):
    """The watch's own XML-RPC call (bounded, unlike rosgraph's): the master's reply [code,
    message, value] gives /run_id when the code says so; a master still starting has none."""
    import threading
    from xmlrpc.server import SimpleXMLRPCServer

    from app.ros import master

    asked = []
    server = SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False)
    server.register_function(lambda caller, key: asked.append((caller, key)) or reply, "getParam")
    threading.Thread(target=server.handle_request, daemon=True).start()
    try:
        assert master._run_id(f"http://127.0.0.1:{server.server_address[1]}/") == run_id
    finally:
        server.server_close()
    assert asked == [("/pointing_cell_watch", "/run_id")]
