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
  the snap actions and moves the robot through its actions; the tree as text on ``~tree``; each
  question it asks ("The left or the right big bolt?") also as JSON on ``QUESTIONS`` (its
  kind and options: a display can show them; the simulated operator answers them).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from typing import Any

import py_trees
import rospy
from geometry_msgs.msg import PointStamped
from pointing_cell_msgs.msg import DetectionArray, PersonPointerArray
from std_msgs.msg import String

from app.cell import CellConfig
from app.errors import InputError
from app.ros import master
from app.ros.convert import WORKPLANE_FRAME, detections, detections_msg, gesture_point, people_msg, point_stamped
from app.ros.master import init_node
from app.ros.robot_client import ActionRobot
from app.ros.robot_server import RobotActionServers
from app.ros.snap_actions import ActionSnapServer, SnapActionServers
from app.ros.topics import PEOPLE, POINTERS, QUESTIONS, READY
from app.runtime.assembly import assemble, assemble_front, in_process_servers
from app.runtime.decision import snapshot
from app.runtime.tick import TickClock, TickLoop
from app.viewer.server import serving
from skills.events import LIVE_EVENTS, Event, EventLog
from skills.snap.inputs import InputWriter
from skills.speaker import SECONDS_PER_CHARACTER


def _log(e: Event) -> None:
    rospy.loginfo(f"{e.kind}: {e.fields}")


OPERATOR = 0  # the person id given to the pointer topics' points: they carry the operator's only


def subscribe_inputs(cell: CellConfig, inputs: InputWriter, clock: Callable[[], float]) -> list[Any]:
    """The snap inputs (or the decision node's gate in front of them) fed from the pointer and
    detection topics, stamped on ``clock``. The pointer topics carry only the operator's
    gestures (the gesturing node chose them)."""
    base_from_workplane = cell.robot.base_from_workplane
    workplane_from_base = base_from_workplane.inverse()
    inputs.set_operator(OPERATOR)

    def pointer(arm: str) -> Callable[[PointStamped], None]:
        return lambda msg: inputs.add_gesture(gesture_point(msg, arm, clock(), base_from_workplane))

    subs = [rospy.Subscriber(topic, PointStamped, pointer(arm), queue_size=50) for arm, topic in POINTERS.items()]

    def detected(msg: DetectionArray) -> None:
        inputs.set_detections(detections(msg, clock(), workplane_from_base))

    subs.append(rospy.Subscriber("/detections", DetectionArray, detected, queue_size=5))
    return subs


def snap(cell: CellConfig) -> None:
    init_node("snap")
    clock = rospy.get_time
    front = assemble_front(cell, clock, EventLog(clock, keep=LIVE_EVENTS))
    subs = subscribe_inputs(cell, front.inputs, clock)
    subs.append(rospy.Subscriber("speech_transcript", String, lambda m: front.hear(m.data), queue_size=10))
    SnapActionServers(in_process_servers(front), list(cell.classes), cell.robot.base_from_workplane)
    ready = say_ready("snap")
    rospy.loginfo("snap servers up")
    rospy.spin()
    ready.unregister()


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


def decision(cell: CellConfig, voice: str = "topic", wait_s: float = 30.0,
             viewer: tuple[str, int] | None = None) -> None:  # fmt: skip
    init_node("decision")
    clock = TickClock(rospy.get_time)  # one time a tick for the tree; the callbacks stamp with the time now
    events = EventLog(clock, keep=LIVE_EVENTS)
    events.listeners.append(_log)
    front = assemble_front(cell, clock, events, gated=True)  # the callbacks' inputs wait for the next tick
    subs = subscribe_inputs(cell, front.writer, clock)
    subs.append(rospy.Subscriber("speech_transcript", String, lambda m: front.hear(m.data), queue_size=10))
    workplane_from_base = cell.robot.base_from_workplane.inverse()
    names = dict.fromkeys(n for ns in cell.snap.servers.values() for n in ns)
    servers = {n: ActionSnapServer(n, list(cell.classes), workplane_from_base) for n in names}
    for server in servers.values():
        if not server.connect(wait_s):
            raise InputError(f"snap action server {server.name}: not there after {wait_s:.0f} s "
                             "(python -m app ros snap starts them)")  # fmt: skip
    robot = ActionRobot(cell.classes, cell.robot.base_from_workplane)
    robot.connect(wait_s)
    questions = rospy.Publisher(QUESTIONS, String, queue_size=10)

    def publish_question(event: Any) -> None:
        if event.kind == "question":
            questions.publish(String(data=json.dumps({"t": event.t, **event.fields})))

    events.listeners.append(publish_question)
    spoken: Any = TopicVoice(rospy.Publisher("feedback_text", String, queue_size=20), clock)
    if voice != "topic":
        from skills.speaker import EspeakVoice, Pyttsx3Voice

        spoken = BothVoices(spoken, EspeakVoice() if voice == "espeak" else Pyttsx3Voice())
    assembled = assemble(front, robot=robot, voice=spoken, servers=servers)
    tree, speaker = assembled.tree, assembled.speaker
    tree_pub = rospy.Publisher("~tree", String, queue_size=2, latch=True)
    shown = [""]

    def publish_tree(tree: py_trees.trees.BehaviourTree) -> None:
        """A post-tick handler: the tree's snapshot as JSON, when what ran changed."""
        shot = snapshot(tree, clock())
        if shot.text != shown[0]:
            shown[0] = shot.text
            tree_pub.publish(String(data=json.dumps(shot.as_dict())))

    tree.add_post_tick_handler(publish_tree)
    with serving(viewer, cell, f"ROS decision node {rospy.get_name()}") as viewing:
        assembled.observer.sinks.extend(viewing.sinks)
        ready = say_ready("decision")  # kept: the latched line lives as long as its publisher
        rospy.loginfo("decision layer up")
        assert front.gate is not None
        loop = TickLoop(tree, cell.dialogue.tick_hz, speaker.poll, admit=front.gate.admit, clock=clock)
        rospy.on_shutdown(loop.stopping.set)
        loop.run()
        robot.stop()
        ready.unregister()


SETTLE_S = 1.0  # after the last connection: the board's detections reach every node's filter


def say_ready(role: str) -> Any:
    """The latched "ROLE NODE_NAME" on ``READY`` that sim_cell waits for; keep the publisher."""
    ready = rospy.Publisher(READY, String, queue_size=1, latch=True)
    ready.publish(String(data=f"{role} {rospy.get_name()}"))
    return ready


def _wait_for_listeners(publishers: list[Any], wait_s: float, meanwhile: Callable[[], None]) -> None:
    """A ready handshake, at most ``wait_s``, waited for once with a line in the log: until the
    decision node says it is ready on ``READY`` (so are the snap servers it waits for) and every
    node that said so is connected to each of ``publishers``. rospy counts a connection only
    once the subscriber's side has made it, and nodes connect in any order on a busy machine:
    without this, the script's first words, points or detections went to nobody.
    ``meanwhile`` runs at 10 Hz while waiting and for ``SETTLE_S`` after."""
    ready: dict[str, str] = {}  # role: node name

    def heard(msg: String) -> None:
        role, _, node = msg.data.partition(" ")
        ready[role] = node

    sub = rospy.Subscriber(READY, String, heard, queue_size=10)

    def missing() -> list[str]:
        if "decision" not in ready:
            return [f"{READY} from the decision node"]
        return [f"{p.resolved_name} to {node}" for p in publishers for node in sorted(ready.values())
                if node not in {c.endpoint_id for c in list(p.impl.connections)}]  # fmt: skip

    def keep_showing(until: Callable[[], bool]) -> None:
        while not until() and not rospy.is_shutdown():
            meanwhile()
            time.sleep(0.1)

    deadline = time.monotonic() + wait_s
    if gaps := missing():
        rospy.loginfo(f"waiting up to {wait_s:.0f} s for the cell's nodes: {', '.join(gaps)}")
    keep_showing(lambda: not missing() or time.monotonic() > deadline)
    if gaps := missing():
        rospy.logwarn(f"not connected after {wait_s:.0f} s ({', '.join(gaps)}): starting anyway")
    sub.unregister()
    settled = time.monotonic() + SETTLE_S
    keep_showing(lambda: time.monotonic() >= settled)


def sim_cell(cell: CellConfig, scenario: str | None, wait_s: float = 60.0) -> None:
    import numpy as np

    from app.sim.cell import SimulatedCell, SimulatedOperator
    from app.sim.operator import PointingError
    from app.sim.scenario import load_scenario, people_for

    init_node("sim_cell")
    start: float | None = None  # the script's time starts once the cell's nodes listen

    def clock() -> float:
        return 0.0 if start is None else time.monotonic() - start

    bystanders: list[SimulatedOperator] = []
    if scenario:
        loaded = load_scenario(scenario)
        cell = loaded.cell  # its world: the objects and areas it puts on the board
        operator, bystanders = people_for(loaded)
    else:
        operator = SimulatedOperator(cell, "right", PointingError.exact(), [], np.random.default_rng(0))
    transcripts = rospy.Publisher("speech_transcript", String, queue_size=10)

    def said(text: str) -> None:  # the operator's words go out on the topic, as a recogniser's transcripts
        transcripts.publish(String(data=text))

    sim = SimulatedCell(cell, clock, EventLog(clock, keep=LIVE_EVENTS), operator, bystanders=bystanders, says=said)
    RobotActionServers(sim.robot, cell.robot.base_from_workplane.inverse())
    pointers = {arm: rospy.Publisher(topic, PointStamped, queue_size=50) for arm, topic in POINTERS.items()}
    people = rospy.Publisher(PEOPLE, PersonPointerArray, queue_size=10)
    detections_pub = rospy.Publisher("/detections", DetectionArray, queue_size=5)

    def asked(msg: String) -> None:  # the operator hears the cell's question (and answers it)
        try:
            q = json.loads(msg.data)
            operator.asked(clock(), str(q["by"]), {str(k): str(v) for k, v in dict(q["options"]).items()})
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            rospy.logwarn(f"{QUESTIONS}: not a question ({exc}): {msg.data[:80]!r}")

    rospy.Subscriber(QUESTIONS, String, asked, queue_size=10)
    sent: dict[tuple[int, str], float] = {}
    rate = rospy.Rate(30)

    def show_the_board() -> None:
        """The board as the detector sees it at t = 0, before anybody speaks or points."""
        sim.perception.detections(sim.detector.detect(clock()))
        detections_pub.publish(
            detections_msg(
                sim.inputs.detections(clock()), rospy.Time.now(), cell.robot.base_frame, cell.robot.base_from_workplane
            )
        )

    _wait_for_listeners([transcripts, detections_pub, *pointers.values()], wait_s, show_the_board)
    start = time.monotonic()  # the script's time starts now: its first words reach every node
    rospy.loginfo("simulated cell up")
    while not rospy.is_shutdown():
        sim.step()
        now = rospy.Time.now()
        fresh = [
            p
            for p in sim.inputs.latest_gestures(since=clock() - 1.0, everyone=True)
            if sent.get((p.person_id, p.arm)) != p.stamp
        ]
        for point in fresh:
            sent[(point.person_id, point.arm)] = point.stamp
            if point.person_id == sim.inputs.operator:  # the reference's topics: the operator's only
                pointers[point.arm].publish(point_stamped(point.p_workplane, WORKPLANE_FRAME, now))
        if fresh:
            people.publish(people_msg(fresh, sim.inputs.operator, now))
        detections_pub.publish(
            detections_msg(
                sim.inputs.detections(clock()), rospy.Time.now(), cell.robot.base_frame, cell.robot.base_from_workplane
            )
        )
        rate.sleep()


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    master.WAIT_S = args.wait
    if args.node == "robot":
        from app.sim.robot import SimulatedRobot
        from app.sim.world import World

        init_node("sim_robot")
        start = time.monotonic()
        sim = SimulatedRobot(World(cell.objects, cell.areas), lambda: time.monotonic() - start,
                             cell.robot.base_from_workplane)  # fmt: skip
        RobotActionServers(sim, cell.robot.base_from_workplane.inverse())
        rospy.spin()
    elif args.node == "snap":
        snap(cell)
    elif args.node == "gesture":
        from app.ros import gesture_node

        if not args.workplane:
            raise InputError("--workplane: the gesture node needs one (python -m app calibrate ... --out W.yaml)")
        camera = args.camera or None  # `--camera=` (a launch file's empty argument): the topics come from elsewhere
        if args.loop and not (camera or "").startswith("folder:"):
            raise InputError(f"--loop: plays a recorded folder over and over (--camera folder:DIR), not {camera}")
        gesture_node.run(cell, args.workplane, args.poses, camera, loop=args.loop)
    elif args.node == "speech":
        from app.ros import speech_node

        speech_node.run(cell, args.wav)
    elif args.node == "decision":
        decision(cell, args.voice, wait_s=args.wait, viewer=args.viewer)
    else:
        sim_cell(cell, args.scenario, wait_s=args.wait)
    return master.RESTART_EXIT if master.restarted.is_set() else 0  # 75: start me again, registered
