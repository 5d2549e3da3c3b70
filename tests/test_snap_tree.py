import itertools

import py_trees
import pytest
from py_trees.common import Status

from modalities.speech import UtteranceParser
from skills.clock import ManualClock
from skills.snap.goal import SnapFailure, SnapFeedback, SnapGoal, SnapResult, TargetType
from skills.snap.server import SnapStatus
from trees.errors import TreeSetupError
from trees.snap import RequestSnap, create_snap_selection, snap_blackboard

from .snap_helpers import FPS, Rig


class ScriptedServer:
    """A snap server that answers after a given number of polls: succeeds, or aborts."""

    def __init__(self, name: str, polls: int, answer: str | None, confidence: float = 0.8, is_group: bool = False):
        self.name, self.polls, self.answer, self.confidence, self.is_group = name, polls, answer, confidence, is_group
        self.status = SnapStatus.IDLE
        self.sent: list[SnapGoal] = []
        self.cancelled = 0
        self._n = 0

    def send(self, goal):
        self.sent.append(goal)
        self.status, self._n = SnapStatus.ACTIVE, 0

    def poll(self):
        if self.status is SnapStatus.ACTIVE:
            self._n += 1
            if self._n >= self.polls:
                self.status = SnapStatus.SUCCEEDED if self.answer else SnapStatus.ABORTED
        return self.status

    def cancel(self):
        if self.status is SnapStatus.ACTIVE:
            self.cancelled += 1
            self.status = SnapStatus.CANCELLED

    @property
    def result(self):
        if self.status is not SnapStatus.SUCCEEDED:
            return None
        return SnapResult(
            self.answer, TargetType.OBJECT, "big_bolt", (0, 0, 0), self.is_group, self.confidence, self.name
        )

    @property
    def failure(self):
        return SnapFailure(f"{self.name} gave up") if self.status is SnapStatus.ABORTED else None

    @property
    def feedback(self):
        return SnapFeedback(f"{self.name} working")


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def race(servers, policy="first_valid", window_s=0.5, clock=None):
    bb = snap_blackboard("test")
    root = create_snap_selection("Select", [s.name for s in servers], policy=policy, window_s=window_s, clock=clock)
    for node in root.iterate():
        node.setup(snap_servers={s.name: s for s in servers})
    return root, bb


def tick_until_done(root, limit=100, clock=None):
    for i in range(limit):
        root.tick_once()
        if clock:
            clock.advance(0.1)
        if root.status is not Status.RUNNING:
            return i + 1
    return limit


@pytest.mark.parametrize("order", list(itertools.permutations([1, 3, 5])))
def test_the_first_valid_answer_wins_and_the_others_are_cancelled(order):
    servers = [ScriptedServer(f"s{i}", polls, f"obj{i}") for i, polls in enumerate(order)]
    root, bb = race(servers)
    ticks = tick_until_done(root)
    fastest = min(range(3), key=lambda i: order[i])
    assert root.status is Status.SUCCESS and ticks == 1
    assert bb.get("/snap/result").target_id == f"obj{fastest}"
    assert bb.get("/snap/server") == f"s{fastest}"
    for i, s in enumerate(servers):
        assert s.cancelled == (0 if i == fastest else 1)


def test_a_failing_server_does_not_fail_the_selection():
    # py_trees' Parallel(SuccessOnOne) would return FAILURE on the first tick here
    servers = [ScriptedServer("speech", 1, None), ScriptedServer("gesture", 4, "bb1")]
    parallel = py_trees.composites.Parallel(
        "py_trees", py_trees.common.ParallelPolicy.SuccessOnOne(), children=[RequestSnap(s.name) for s in servers]
    )
    for node in parallel.iterate():
        node.setup(snap_servers={s.name: s for s in servers})
    snap_blackboard("test")
    parallel.tick_once()
    assert parallel.status is Status.FAILURE  # the pitfall

    servers = [ScriptedServer("speech", 1, None), ScriptedServer("gesture", 4, "bb1")]
    root, bb = race(servers)
    root.tick_once()
    assert root.status is Status.RUNNING and "gesture working" in root.feedback_message
    tick_until_done(root)
    assert root.status is Status.SUCCESS and bb.get("/snap/result").target_id == "bb1"


def test_all_failing_fails_with_every_reason():
    servers = [ScriptedServer("a", 2, None), ScriptedServer("b", 3, None)]
    root, bb = race(servers)
    assert tick_until_done(root) == 3
    assert root.status is Status.FAILURE
    assert bb.get("/snap/failure") == "a gave up; b gave up"
    assert bb.get("/snap/result") is None


def test_best_within_window_keeps_the_most_confident():
    clock = ManualClock()
    servers = [
        ScriptedServer("quick", 1, "q", 0.4),
        ScriptedServer("sure", 3, "s", 0.9),
        ScriptedServer("late", 30, "l", 1.0),
    ]
    root, bb = race(servers, policy="best_within_window", window_s=0.5, clock=clock)
    ticks = tick_until_done(root, clock=clock)
    assert root.status is Status.SUCCESS
    assert bb.get("/snap/result").target_id == "s"  # "late" came after the window
    assert ticks == 6  # the first answer at tick 1, the window closes 0.5 s later
    assert servers[2].cancelled == 1


def test_an_interrupted_selection_cancels_every_running_goal():
    servers = [ScriptedServer("a", 50, "x"), ScriptedServer("b", 50, "y")]
    root, _ = race(servers)
    root.tick_once()
    root.stop(Status.INVALID)  # a higher priority (stop) took over
    assert [s.cancelled for s in servers] == [1, 1]


def test_setup_without_the_server_is_a_typed_error():
    node = RequestSnap("gesture_object")
    with pytest.raises(TreeSetupError, match="gesture_object"):
        node.setup(snap_servers={"speech_object": object()})


def t2_setup(cell):
    """Two big bolts with a small one between them, and the object selection of the cell."""
    rig = Rig(cell)
    rig.detect(
        [("bb1", "big_bolt", (0.30, 0.30)), ("bb2", "big_bolt", (0.45, 0.30)), ("sb1", "small_bolt", (0.36, 0.30))]
    )
    bb = snap_blackboard("flow")
    servers = cell.snap.servers["object"]
    root = create_snap_selection("Select", servers, policy="first_valid", window_s=0.5, clock=rig.clock)
    for node in root.iterate():
        node.setup(snap_servers=rig.servers)
    return rig, bb, root


def test_group_flow_speech_narrows_the_gesture_server(cell):
    """T2: "pick the big bolt" -> several big bolts -> the gesture decides among them only."""
    rig, bb, root = t2_setup(cell)
    rig.inputs.utterances.push(rig.clock.now, UtteranceParser(cell).parse("pick the big bolt"))
    bb.set("/snap/group", "big_bolt")  # the flow passes the command's class
    rig.clock.advance(0.01)
    root.tick_once()
    assert root.status is Status.RUNNING
    assert bb.get("/snap/group") == "big_bolt"
    for _ in range(30):  # pointing nearest the small bolt, between the big ones, closer to bb1
        rig.clock.advance(1 / FPS)
        rig._detect(0.0)
        rig.point("right", (0.35, 0.30))
        root.tick_once()
        if root.status is not Status.RUNNING:
            break
    assert root.status is Status.SUCCESS
    result = bb.get("/snap/result")
    assert (result.target_id, bb.get("/snap/server")) == ("bb1", "gesture_object")
    assert rig.servers["gesture_object"].goal.group == "big_bolt"


def test_group_flow_when_the_group_is_said_after_the_prompt(cell):
    rig, bb, root = t2_setup(cell)
    parser = UtteranceParser(cell)
    for i in range(40):
        rig.clock.advance(1 / FPS)
        rig._detect(0.0)
        if i == 3:
            rig.inputs.utterances.push(rig.clock.now, parser.parse("the big bolts"))
        rig.point("right", (0.37, 0.30))  # the small bolt is nearest; bb1 is 7 cm, bb2 8 cm away
        root.tick_once()
        if root.status is not Status.RUNNING:
            break
    assert bb.get("/snap/group") == "big_bolt"
    assert root.status is Status.SUCCESS and bb.get("/snap/result").target_id == "bb1"


def test_the_race_tick_by_tick_every_child_status():
    # speech gives up on the 1st poll, gesture answers on the 3rd, a slow one would on the 9th
    servers = [ScriptedServer("speech", 1, None), ScriptedServer("gesture", 3, "bb1"), ScriptedServer("slow", 9, "x")]
    root, bb = race(servers)
    speech, gesture, slow = root.children
    expected = [  # (race, speech, gesture, slow) after each tick
        (Status.RUNNING, Status.FAILURE, Status.RUNNING, Status.RUNNING),
        (Status.RUNNING, Status.FAILURE, Status.RUNNING, Status.RUNNING),
        (Status.SUCCESS, Status.FAILURE, Status.SUCCESS, Status.INVALID),  # the slow one stopped: cancelled
    ]
    for tick, want in enumerate(expected, start=1):
        root.tick_once()
        assert (root.status, speech.status, gesture.status, slow.status) == want, f"tick {tick}"
        assert root.feedback_message, f"tick {tick}: the race says how it goes"
    assert servers[0].sent and servers[0].cancelled == 0  # finished children are not ticked again
    assert len(servers[0].sent) == 1 and servers[2].cancelled == 1
    assert bb.get("/snap/result").target_id == "bb1" and bb.get("/snap/server") == "gesture"


def test_a_group_answer_narrows_and_the_race_goes_on_tick_by_tick():
    servers = [ScriptedServer("speech", 1, "big_bolt", is_group=True), ScriptedServer("gesture", 2, "bb2")]
    root, bb = race(servers)
    speech, gesture = root.children
    root.tick_once()
    assert (root.status, speech.status, gesture.status) == (Status.RUNNING, Status.SUCCESS, Status.RUNNING)
    assert bb.get("/snap/group") == "big_bolt" and bb.get("/snap/result") is None
    root.tick_once()
    assert (root.status, speech.status, gesture.status) == (Status.SUCCESS, Status.SUCCESS, Status.SUCCESS)
    assert bb.get("/snap/result").target_id == "bb2"


def test_the_race_renders_as_a_parallel_with_its_children():
    servers = [ScriptedServer("gesture_object", 1, "a"), ScriptedServer("speech_object", 1, "b")]
    root, _ = race(servers)
    assert isinstance(root, py_trees.composites.Parallel)
    text = py_trees.display.ascii_tree(root)
    assert text.splitlines()[0].startswith("/_/ Select")  # py_trees' parallel symbol
    assert "--> Ask gesture_object" in text and "--> Ask speech_object" in text
    dot = py_trees.display.dot_tree(root).to_string()
    assert "Ask gesture_object" in dot and "Ask speech_object" in dot
