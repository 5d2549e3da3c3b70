"""``python -m app ros NODE``: the cell's ROS nodes (topic names: :mod:`app.ros.topics`, all
relative, so that a namespace moves a whole cell).

- ``sim_cell``: the simulated cell (operator, camera, refinery, detector and the robot's
  ``Pick``/``Place``/``Give`` action servers on the same world), publishing
  ``gesture_pointer/{left,right}_pointer``, ``detections`` and ``speech/transcript`` as the
  real gesturing, detection and speech nodes would; the operator follows a scenario's script.
- ``robot``: the simulated robot's action servers alone.
- ``snap``: the snap servers (one ``Snap`` action server per strategy) on those topics; what
  was said reaches them from the decision node, parsed once (``cell/utterance``).
- ``gesture``: the gesturing node (:mod:`app.ros.gesture_node`); ``speech``: the recogniser
  (:mod:`app.ros.speech_node`);
- ``decision``: the tree; hears ``speech/transcript`` (and the reference's plain
  ``speech_transcript``), the one node that parses what was said; says on ``feedback_text``
  (and aloud with ``--voice espeak|pyttsx3``), selects through the snap actions and moves the
  robot through its actions; the tree on ``~tree`` (``TreeSnapshot``); each question it asks
  ("The left or the right big bolt?") also on ``cell/question`` (``Question``: its kind and
  answers, which a display shows and the simulated operator answers).

The world (objects and areas) is one fact for a session: with ``--scenario FILE`` every node
takes the scenario's; each node that listens says its world's digest with its ready line, and
``sim_cell`` refuses to start a scenario whose world another node does not share.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import py_trees
import rospy
from geometry_msgs.msg import PointStamped
from pointing_cell_msgs.msg import DetectionArray, PersonPointerArray, Question, Transcript, TreeSnapshot
from pointing_cell_msgs.msg import Utterance as UtteranceMsg
from std_msgs.msg import String

from app.cell import CellConfig
from app.errors import InputError
from app.ros import master
from app.ros.convert import (
    WORKPLANE_FRAME,
    detections,
    detections_msg,
    gesture_point,
    people_msg,
    point_stamped,
    question,
    question_msg,
    transcript,
    transcript_msg,
    tree_snapshot_msg,
    utterance,
    utterance_msg,
)
from app.ros.frames import CellFrames
from app.ros.master import init_node, subscribe
from app.ros.robot_client import ActionRobot
from app.ros.robot_server import serve_simulated_robot
from app.ros.snap_actions import ActionSnapServer, SnapActionServers
from app.ros.topics import (
    DETECTIONS,
    FEEDBACK,
    PEOPLE,
    POINTERS,
    QUESTIONS,
    READY,
    TRANSCRIPT,
    TRANSCRIPTS,
    TREE,
    UTTERANCES,
)
from app.runtime.assembly import CellFront, assemble, assemble_front, in_process_servers
from app.runtime.decision import snapshot, watch
from app.runtime.tick import TickClock, TickLoop
from app.viewer.server import serving
from skills.events import LIVE_EVENTS, Event, EventLog
from skills.snap.inputs import InputWriter
from skills.speaker import ConsoleVoice

if TYPE_CHECKING:
    from app.sim.scenario import Scenario


def _log(e: Event) -> None:
    rospy.loginfo(f"{e.kind}: {e.fields}")


OPERATOR = 0  # the person id given to the pointer topics' points: they carry the operator's only


REFUSED_EVERY_S = 5.0  # an input refused for its frame is logged at most this often


def subscribe_inputs(frames: CellFrames, inputs: InputWriter, clock: Callable[[], float]) -> list[Any]:
    """The snap inputs (or the decision node's gate in front of them) fed from the pointer and
    detection topics, stamped on ``clock``. The pointer topics carry only the operator's
    gestures (the gesturing node chose them). Each message is read in the frame its header
    names; one that ``frames`` cannot place is refused, and said in the log."""
    inputs.set_operator(OPERATOR)

    def refused(topic: str, e: Exception) -> None:
        rospy.logwarn_throttle(REFUSED_EVERY_S, f"{topic}: refused: {e}")

    def pointer(arm: str) -> Callable[[PointStamped], None]:
        def heard(msg: PointStamped) -> None:
            try:
                point = gesture_point(msg, arm, clock(), frames.workplane_from, frames.base_from_workplane)
            except LookupError as e:
                return refused(POINTERS[arm], e)
            inputs.add_gesture(point)

        return heard

    subs = [subscribe(topic, PointStamped, pointer(arm), queue_size=50) for arm, topic in POINTERS.items()]

    def detected(msg: DetectionArray) -> None:
        try:
            found = detections(msg, clock(), frames.workplane_from)
        except LookupError as e:
            return refused(DETECTIONS, e)
        inputs.set_detections(found)

    subs.append(subscribe(DETECTIONS, DetectionArray, detected, queue_size=5))
    return subs


def world_digest(cell: CellConfig) -> str:
    """A short digest of what every node of a session must agree on: the classes (their
    order numbers them on the wire), the objects the cell file or scenario places, the areas."""
    objects = sorted((o.id, o.class_id, tuple(round(float(v), 4) for v in o.at)) for o in cell.objects)
    areas = sorted((a.id, repr(a)) for a in cell.areas.values())
    return hashlib.sha1(repr((list(cell.classes), objects, areas)).encode()).hexdigest()[:12]


def snap(cell: CellConfig) -> None:
    init_node("snap")
    clock = rospy.get_time
    frames = CellFrames.of(cell.robot)
    front = assemble_front(cell, clock, EventLog(clock, keep=LIVE_EVENTS))
    subs = subscribe_inputs(frames, front.inputs, clock)
    heard = front.inputs.utterances

    def understood(msg: UtteranceMsg) -> None:
        """What the decision node heard and parsed, at the time it heard it: read by the
        speech strategies (``since`` a goal's start), never consumed by a tree here."""
        heard.push(msg.header.stamp.to_sec(), utterance(msg))
        heard.clear()

    subs.append(subscribe(UTTERANCES, UtteranceMsg, understood, queue_size=20))
    SnapActionServers(in_process_servers(front), list(cell.classes), frames)
    ready = say_ready("snap", cell)
    rospy.loginfo("snap servers up")
    rospy.spin()
    ready.unregister()


def hear_transcripts(front: CellFront) -> list[Any]:
    """The decision node's ears: ours (``Transcript``, with the recogniser's confidence) and
    the reference's plain ``std_msgs/String`` (confidence unknown)."""

    def typed(msg: Transcript) -> None:
        front.hear(*transcript(msg))

    return [subscribe(TRANSCRIPTS, Transcript, typed, queue_size=10),
            subscribe(TRANSCRIPT, String, lambda m: front.hear(m.data), queue_size=10)]  # fmt: skip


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


class TopicVoice(ConsoleVoice):
    """The speaker's voice on ``feedback_text`` (a sound_play node or a display speaks it); it
    is "speaking" as long as saying the line would take. ``voiced`` hear each line as it goes
    out (the question it asks goes on ``cell/question`` then: heard, not queued)."""

    def __init__(self, publisher: Any, clock: Callable[[], float]) -> None:
        super().__init__(clock)
        self.publisher = publisher
        self.voiced: list[Callable[[str], None]] = []

    def start(self, text: str) -> None:
        self.publisher.publish(String(data=text))
        super().start(text)
        for listener in self.voiced:
            listener(text)


def decision(cell: CellConfig, voice: str = "topic", wait_s: float = 30.0,
             viewer: tuple[str, int] | None = None, record: str | None = None) -> None:  # fmt: skip
    """The decision layer on ROS; ``record``: the session's recording (MCAP), as ``run``'s."""
    init_node("decision")
    clock = TickClock(rospy.get_time)  # one time a tick for the tree; the callbacks stamp with the time now
    events = EventLog(clock, keep=LIVE_EVENTS)
    events.listeners.append(_log)
    frames = CellFrames.of(cell.robot)
    front = assemble_front(cell, clock, events, gated=True)  # the callbacks' inputs wait for the next tick
    subs = [*subscribe_inputs(frames, front.writer, clock), *hear_transcripts(front)]
    passed_on = rospy.Publisher(UTTERANCES, UtteranceMsg, queue_size=20)
    front.hearing.understood.append(lambda u, at: passed_on.publish(utterance_msg(u, rospy.Time.from_sec(at))))
    names = dict.fromkeys(n for ns in cell.snap.servers.values() for n in ns)
    servers = {n: ActionSnapServer(n, list(cell.classes), frames) for n in names}
    for server in servers.values():
        if not server.connect(wait_s):
            raise InputError(f"snap action server {server.name}: not there after {wait_s:.0f} s "
                             "(python -m app ros snap starts them)")  # fmt: skip
    robot = ActionRobot(cell.classes, frames)
    robot.connect(wait_s)
    questions = rospy.Publisher(QUESTIONS, Question, queue_size=10)
    asked: dict[str, Question] = {}  # a question asked, until the voice says it
    voiced = [""]  # the line the voice was given last

    def ask(event: Any) -> None:  # (the speaker may have voiced it already: the event comes after)
        if event.kind == "question":
            asked[event.fields["text"]] = question_msg(event.fields, rospy.Time.now())
            if voiced[0] == event.fields["text"]:
                publish_question(voiced[0])

    def publish_question(text: str) -> None:  # as it is said, never before (an answer follows what was heard)
        voiced[0] = text
        if (msg := asked.pop(text, None)) is not None:
            msg.header.stamp = rospy.Time.now()
            questions.publish(msg)

    events.listeners.append(ask)
    topic_voice = TopicVoice(rospy.Publisher(FEEDBACK, String, queue_size=20), clock)
    topic_voice.voiced.append(publish_question)
    spoken: Any = topic_voice
    if voice != "topic":
        from skills.speaker import EspeakVoice, Pyttsx3Voice

        spoken = BothVoices(spoken, EspeakVoice() if voice == "espeak" else Pyttsx3Voice())
    recorder = None
    if record is not None:
        from app.runtime.recording import SessionRecorder, live_epoch_ns

        session = {"kind": "run", "name": f"ROS decision node {rospy.get_name()}", "cell": cell.source}
        recorder = SessionRecorder(_unused(Path(record)), session, {"cell.yaml": Path(cell.source)}, clock=clock,
                                   epoch_ns=live_epoch_ns(clock))  # fmt: skip
    assembled = assemble(front, robot=robot, voice=spoken, servers=servers, recorder=recorder)
    tree, speaker = assembled.tree, assembled.speaker
    tree_pub = rospy.Publisher(TREE, TreeSnapshot, queue_size=2, latch=True)
    shown = [""]

    def publish_tree(tree: py_trees.trees.BehaviourTree) -> None:
        """A post-tick handler: the tree's snapshot, when what ran changed."""
        shot = snapshot(tree, clock())
        if shot.text != shown[0]:
            shown[0] = shot.text
            tree_pub.publish(tree_snapshot_msg(shot, rospy.Time.from_sec(shot.t)))

    watch(tree, publish_tree)
    with serving(viewer, cell, f"ROS decision node {rospy.get_name()}") as viewing:
        assembled.observer.sinks.extend(viewing.sinks)
        ready = say_ready("decision", cell)  # kept: the latched line lives as long as its publisher
        rospy.loginfo("decision layer up")
        assert front.gate is not None
        loop = TickLoop(tree, cell.dialogue.tick_hz, speaker.poll, admit=front.gate.admit, clock=clock)
        rospy.on_shutdown(loop.stopping.set)
        try:
            loop.run()
        finally:
            if recorder is not None:
                recorder.close()
        robot.stop()
        ready.unregister()
        for sub in subs:
            sub.unregister()


SETTLE_S = 1.0  # after the last connection: the board's detections reach every node's filter


def _unused(path: Path) -> Path:
    """``path``, or when it exists (a decision node started again after its master
    restarted, with the same options) ``NAME-2.mcap``, ``NAME-3.mcap`` ...: no recording is
    written over."""
    n, fresh = 1, path
    while fresh.exists():
        n += 1
        fresh = path.with_name(f"{path.stem}-{n}{path.suffix}")
    return fresh


def say_ready(role: str, cell: CellConfig) -> Any:
    """The latched "ROLE NODE_NAME WORLD_DIGEST" on ``READY`` that sim_cell waits for; keep
    the publisher."""
    ready = rospy.Publisher(READY, String, queue_size=1, latch=True)
    ready.publish(String(data=f"{role} {rospy.get_name()} {world_digest(cell)}"))
    return ready


class WorldMismatchError(InputError):
    """A node of the session works on another world than the scenario's."""


def _wait_for_listeners(publishers: dict[Any, tuple[str, ...]], wait_s: float, meanwhile: Callable[[], None],
                        world: str) -> None:  # fmt: skip
    """A ready handshake, at most ``wait_s``, waited for once with a line in the log: until the
    decision node says it is ready on ``READY`` (so are the snap servers it waits for) and each
    of ``publishers`` is connected to every node of the roles it names that said so. rospy counts a connection only
    once the subscriber's side has made it, and nodes connect in any order on a busy machine:
    without this, the script's first words, points or detections went to nobody.
    ``meanwhile`` runs at 10 Hz while waiting and for ``SETTLE_S`` after.

    Raises:
        WorldMismatchError: a node that said ready works on another world than ``world`` (the
            digest of this scenario's), so that a command would go to objects or areas the
            scenario does not have.
    """
    ready: dict[str, str] = {}  # role: node name
    worlds: dict[str, str] = {}  # node name: its world's digest

    def heard(msg: String) -> None:
        role, node, digest = [*msg.data.split(" "), "", ""][:3]
        ready[role], worlds[node] = node, digest

    sub = subscribe(READY, String, heard, queue_size=10)

    def missing() -> list[str]:
        if "decision" not in ready:
            return [f"{READY} from the decision node"]
        return [f"{p.resolved_name} to {ready[role]}" for p, roles in publishers.items() for role in roles
                if role in ready and ready[role] not in {c.endpoint_id for c in list(p.impl.connections)}]  # fmt: skip

    def keep_showing(until: Callable[[], bool]) -> None:
        while not until() and not rospy.is_shutdown():
            check_worlds()
            meanwhile()
            time.sleep(0.1)

    def check_worlds() -> None:
        for node, digest in list(worlds.items()):
            if digest != world:
                raise WorldMismatchError(f"{node} works on another world (digest {digest or 'none'}) than this "
                                         f"scenario's ({world}): start it with the same --scenario (the launch "
                                         "file and the compose file pass it to every node)")  # fmt: skip

    deadline = time.monotonic() + wait_s
    if gaps := missing():
        rospy.loginfo(f"waiting up to {wait_s:.0f} s for the cell's nodes: {', '.join(gaps)}")
    keep_showing(lambda: not missing() or time.monotonic() > deadline)
    check_worlds()  # a node that said ready as the wait ended
    if gaps := missing():
        rospy.logwarn(f"not connected after {wait_s:.0f} s ({', '.join(gaps)}): starting anyway")
    sub.unregister()
    settled = time.monotonic() + SETTLE_S
    keep_showing(lambda: time.monotonic() >= settled)


def sim_cell(cell: CellConfig, scenario: Scenario | None, wait_s: float = 60.0) -> None:
    """The simulated cell, its operator following ``scenario`` (``cell`` is its cell).
    After a master restart it ends (:func:`main` returns 0 and says so): a scenario is played
    once, never replayed from its start with the robot repeating its motions."""
    import numpy as np

    from app.sim.cell import SimulatedCell, SimulatedOperator
    from app.sim.operator import PointingError
    from app.sim.scenario import people_for

    init_node("sim_cell")
    start: float | None = None  # the script's time starts once the cell's nodes listen

    def clock() -> float:
        return 0.0 if start is None else time.monotonic() - start

    bystanders: list[SimulatedOperator] = []
    if scenario:
        operator, bystanders = people_for(scenario)
    else:
        operator = SimulatedOperator(cell, "right", PointingError.exact(), [], np.random.default_rng(0))
    transcripts = rospy.Publisher(TRANSCRIPTS, Transcript, queue_size=10)

    def said(text: str) -> None:  # the operator's words go out on the topic, as the speech node's transcripts
        transcripts.publish(transcript_msg(text, None, False, rospy.Time.now()))

    sim = SimulatedCell(cell, clock, EventLog(clock, keep=LIVE_EVENTS), operator, bystanders=bystanders, says=said)
    serve_simulated_robot(sim.robot, cell, CellFrames.of(cell.robot))
    pointers = {arm: rospy.Publisher(topic, PointStamped, queue_size=50) for arm, topic in POINTERS.items()}
    people = rospy.Publisher(PEOPLE, PersonPointerArray, queue_size=10)
    detections_pub = rospy.Publisher(DETECTIONS, DetectionArray, queue_size=5)

    def asked(msg: Question) -> None:  # the operator hears the cell's question (and answers it)
        try:
            kind, options = question(msg)
        except ValueError as exc:
            return rospy.logwarn(f"{QUESTIONS}: not a question ({exc}): {msg.text[:80]!r}")
        operator.asked(clock(), kind, options)

    subscribe(QUESTIONS, Question, asked, queue_size=10)
    sent: dict[tuple[int, str], float] = {}
    rate = rospy.Rate(30)
    robot = cell.robot

    def show_the_board() -> None:
        """The board as the detector sees it at t = 0, before anybody speaks or points."""
        sim.perception.detections(sim.detector.detect(clock()))
        found = sim.inputs.detections(clock())
        detections_pub.publish(detections_msg(found, rospy.Time.now(), robot.base_frame, robot.base_from_workplane))

    listeners = {transcripts: ("decision",), detections_pub: ("snap", "decision"),
                 **dict.fromkeys(pointers.values(), ("snap", "decision"))}  # fmt: skip
    _wait_for_listeners(listeners, wait_s, show_the_board, world_digest(cell))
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
        found = sim.inputs.detections(clock())
        detections_pub.publish(detections_msg(found, now, robot.base_frame, robot.base_from_workplane))
        rate.sleep()


def session(args: argparse.Namespace) -> tuple[CellConfig, Scenario | None]:
    """The cell a node works on and the scenario: the scenario's cell (its cell file and its
    world) when ``--scenario`` names one, else ``--cell``'s."""
    if args.scenario:
        from app.sim.scenario import load_scenario

        scenario = load_scenario(args.scenario)
        return scenario.cell, scenario
    return CellConfig.load(args.cell), None


def main(args: argparse.Namespace) -> int:
    """A node, run until rospy shuts it down: 0, or ``RESTART_EXIT`` (75) after its master
    restarted, for its supervisor to start it again; ``sim_cell`` ends with 0 then (a scenario
    is not replayed). A topic closed under a thread that was still publishing as rospy shut
    down is part of that shutdown, not a crash."""
    if getattr(args, "record", None) and args.node != "decision":
        raise InputError(f"--record: only the decision node records a session, not {args.node}")
    cell, scenario = session(args)
    master.WAIT_S = args.wait
    try:
        with master.quiet_on_shutdown():
            run_node(args, cell, scenario)
    except InputError as e:  # said in one line by the command line; the node's threads must let it exit
        master.end_on_error(str(e))
        raise
    if master.restarted.is_set():
        if args.node == "sim_cell":
            print("sim_cell: the ROS master restarted: this scenario ends here (it is played once, not replayed)",
                  file=sys.stderr, flush=True)  # fmt: skip
            return 0
        return master.RESTART_EXIT  # 75: start me again, registered
    return 0


def run_node(args: argparse.Namespace, cell: CellConfig, scenario: Scenario | None) -> None:
    if args.node == "robot":
        from app.sim.robot import SimulatedRobot
        from app.sim.world import World

        init_node("sim_robot")
        start = time.monotonic()
        world = World(() if args.seen else cell.objects, cell.areas)  # beside a real camera: what it sees
        sim = SimulatedRobot(world, lambda: time.monotonic() - start, cell)
        frames = CellFrames.of(cell.robot)

        def seen(msg: DetectionArray) -> None:
            try:
                world.see(detections(msg, time.monotonic() - start, frames.workplane_from))
            except LookupError as e:
                rospy.logwarn_throttle(REFUSED_EVERY_S, f"{DETECTIONS}: refused: {e}")

        subscribe(DETECTIONS, DetectionArray, seen, queue_size=5)
        serve_simulated_robot(sim, cell, frames)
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
        decision(cell, args.voice, wait_s=args.wait, viewer=args.viewer, record=args.record)
    else:
        sim_cell(cell, scenario, wait_s=args.wait)
