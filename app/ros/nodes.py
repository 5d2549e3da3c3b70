"""``python -m app ros NODE``: the cell's ROS nodes.

- ``sim_cell``: the simulated cell (operator, camera, refinery, detector and the robot's
  ``Pick``/``Place``/``Give`` action servers on the same world), publishing
  ``/gesture_pointer/{left,right}_pointer``, ``/detections`` and ``speech_transcript`` as the
  real gesturing, detection and speech nodes would; the operator follows a scenario's script.
- ``robot``: the simulated robot's action servers alone.
- ``snap``: the snap servers (one ``Snap`` action server per strategy) on those topics.
- ``gesture``: the gesturing node (:mod:`app.ros.gesture_node`); ``speech``: the recogniser
  (:mod:`app.ros.speech_node`);
- ``decision``: the tree; hears ``speech_transcript``, says on ``feedback_text`` (and aloud with
  ``--voice espeak|pyttsx3``), selects through
  the snap actions and moves the robot through its actions; the tree as text on ``~tree``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import py_trees
import rospy
from geometry_msgs.msg import PointStamped
from pointing_cell_msgs.msg import DetectionArray
from std_msgs.msg import String

from app.hearing import Hearing
from app.live import TickLoop
from app.ros.convert import WORKPLANE_FRAME, detections, detections_msg, gesture_point, point_stamped
from app.ros.robot_client import ActionRobot
from app.ros.robot_server import RobotActionServers
from app.ros.snap_actions import ActionSnapServer, SnapActionServers
from modalities.cell import CellConfig
from modalities.detection import DetectionFilter
from modalities.speech import UtteranceQueue
from skills.events import Event, EventLog
from skills.snap.factory import create_servers
from skills.snap.inputs import SnapInputs
from skills.speaker import SECONDS_PER_CHARACTER, Speaker
from trees.behaviours import init_blackboard
from trees.ports import CellPorts
from trees.root import create_root
from trees.snap import snap_blackboard

POINTERS = {"left": "/gesture_pointer/left_pointer", "right": "/gesture_pointer/right_pointer"}


def _log(e: Event) -> None:
    rospy.loginfo(f"{e.kind}: {e.fields}")


def subscribe_inputs(cell: CellConfig, inputs: SnapInputs, clock: Callable[[], float]) -> list[Any]:
    """The snap inputs fed from the pointer and detection topics, stamped on ``clock``."""
    base_from_workplane = cell.robot.base_from_workplane

    def pointer(arm: str) -> Callable[[PointStamped], None]:
        return lambda msg: inputs.add_gesture(gesture_point(msg, arm, clock(), base_from_workplane))

    subs = [rospy.Subscriber(topic, PointStamped, pointer(arm), queue_size=50) for arm, topic in POINTERS.items()]
    subs.append(rospy.Subscriber("/detections", DetectionArray,
                                 lambda m: inputs.set_detections(detections(m, clock())), queue_size=5))  # fmt: skip
    return subs


def snap(cell: CellConfig) -> None:
    rospy.init_node("snap")
    clock = rospy.get_time
    inputs = SnapInputs(DetectionFilter(cell.detection))
    events = EventLog(clock)
    hearing = Hearing(cell, clock, events, UtteranceQueue(), inputs)
    subs = subscribe_inputs(cell, inputs, clock)
    subs.append(rospy.Subscriber("speech_transcript", String, lambda m: hearing.hear(m.data), queue_size=10))
    SnapActionServers(create_servers(cell, inputs, clock), list(cell.classes))
    rospy.loginfo("snap servers up")
    rospy.spin()


class BothVoices:
    """The line on the topic and spoken locally too."""

    def __init__(self, topic: TopicVoice, local: Any) -> None:
        self.topic, self.local = topic, local

    def start(self, text: str) -> None:
        self.topic.start(text)
        self.local.start(text)

    def speaking(self) -> bool:
        return bool(self.local.speaking())

    def interrupt(self) -> None:
        self.topic.interrupt()
        self.local.interrupt()


class TopicVoice:
    """The speaker's voice on ``feedback_text`` (a sound_play node or a display speaks it); it
    is "speaking" as long as saying the line would take."""

    def __init__(self, publisher: Any, clock: Callable[[], float]) -> None:
        self.publisher, self.clock, self._until = publisher, clock, -1.0

    def start(self, text: str) -> None:
        self.publisher.publish(String(data=text))
        self._until = self.clock() + SECONDS_PER_CHARACTER * len(text)

    def speaking(self) -> bool:
        return self.clock() < self._until

    def interrupt(self) -> None:
        self._until = -1.0


def decision(cell: CellConfig, voice: str = "topic", wait_s: float = 30.0) -> None:
    rospy.init_node("decision")
    clock = rospy.get_time
    events = EventLog(clock)
    events.listeners.append(_log)
    inputs, utterances = SnapInputs(DetectionFilter(cell.detection)), UtteranceQueue()
    hearing = Hearing(cell, clock, events, utterances, inputs)
    subs = subscribe_inputs(cell, inputs, clock)
    subs.append(rospy.Subscriber("speech_transcript", String, lambda m: hearing.hear(m.data), queue_size=10))
    workplane_from_base = cell.robot.base_from_workplane.inverse()
    names = dict.fromkeys(n for ns in cell.snap.servers.values() for n in ns)
    servers = {n: ActionSnapServer(n, list(cell.classes), workplane_from_base) for n in names}
    for server in servers.values():
        if not server.connect(wait_s):
            raise RuntimeError(f"the snap action server {server.name} is not there after {wait_s:.0f} s")
    robot = ActionRobot(list(cell.classes), {o.id: o.class_id for o in cell.objects}.get)
    robot.connect(wait_s)
    spoken: Any = TopicVoice(rospy.Publisher("feedback_text", String, queue_size=20), clock)
    if voice != "topic":
        from skills.speaker import EspeakVoice, Pyttsx3Voice

        spoken = BothVoices(spoken, EspeakVoice() if voice == "espeak" else Pyttsx3Voice())
    speaker = Speaker(spoken, events)
    ports = CellPorts(cell, clock, events, utterances, inputs, servers, robot, speaker, cell.areas)
    py_trees.blackboard.Blackboard.clear()
    init_blackboard()
    snap_blackboard("ros")
    root = create_root(cell, clock)
    py_trees.trees.setup(root, ports=ports, snap_servers=servers)
    tree_pub = rospy.Publisher("~tree", String, queue_size=2, latch=True)
    shown = [""]

    def publish_tree() -> None:  # after each tick, when it changed
        text = py_trees.display.unicode_tree(root, show_status=True)
        if text != shown[0]:
            shown[0] = text
            tree_pub.publish(String(data=text))

    rospy.loginfo("decision layer up")
    loop = TickLoop(root, cell.dialogue.tick_hz, speaker.poll, after_tick=publish_tree)
    rospy.on_shutdown(loop.stopping.set)
    loop.run()
    robot.stop()


def sim_cell(cell: CellConfig, scenario: str | None) -> None:
    import numpy as np

    from app.scenario import load_scenario
    from app.sim.cell import SimulatedCell, SimulatedOperator
    from app.sim.operator import PointingError

    rospy.init_node("sim_cell")
    start = time.monotonic()

    def clock() -> float:
        return time.monotonic() - start

    if scenario:
        sc = load_scenario(scenario)
        operator = SimulatedOperator(cell, sc.hand, sc.pointing, sc.script, np.random.default_rng(sc.seed))
    else:
        operator = SimulatedOperator(cell, "right", PointingError.exact(), [], np.random.default_rng(0))
    sim = SimulatedCell(cell, clock, EventLog(clock), operator)
    RobotActionServers(sim.robot)
    transcripts = rospy.Publisher("speech_transcript", String, queue_size=10)
    pointers = {arm: rospy.Publisher(topic, PointStamped, queue_size=50) for arm, topic in POINTERS.items()}
    detections_pub = rospy.Publisher("/detections", DetectionArray, queue_size=5)
    sim.hearing.hear = lambda text: transcripts.publish(String(data=text))  # type: ignore[method-assign]
    sent: dict[str, float] = {}
    rate = rospy.Rate(30)
    rospy.loginfo("simulated cell up")
    while not rospy.is_shutdown():
        sim.step()
        for arm, point in sim.inputs.latest_gestures().items():
            if sent.get(arm) != point.stamp:
                sent[arm] = point.stamp
                pointers[arm].publish(point_stamped(point.p_workplane, WORKPLANE_FRAME, rospy.Time.now()))
        detections_pub.publish(detections_msg(sim.inputs.detections(clock()), rospy.Time.now()))
        rate.sleep()


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    if args.node == "robot":
        from app.sim.robot import SimulatedRobot
        from app.sim.world import World

        rospy.init_node("sim_robot")
        start = time.monotonic()
        sim = SimulatedRobot(World(cell.objects, cell.areas), lambda: time.monotonic() - start,
                             cell.robot.base_from_workplane)  # fmt: skip
        RobotActionServers(sim)
        rospy.spin()
    elif args.node == "snap":
        snap(cell)
    elif args.node == "gesture":
        from app.ros import gesture_node

        if not args.workplane:
            raise SystemExit("error: the gesture node needs --workplane W.yaml (python -m app calibrate ...)")
        gesture_node.run(cell, args.workplane, args.poses, args.camera)
    elif args.node == "speech":
        from app.ros import speech_node

        speech_node.run(cell, args.wav)
    elif args.node == "decision":
        decision(cell, args.voice)
    else:
        sim_cell(cell, args.scenario)
    return 0
