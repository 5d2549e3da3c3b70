"""The one builder of the decision layer: a py_trees BehaviourTree, its snapshots, and how it
renders."""

import inspect
import os
import subprocess
import sys

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

import trees.base
import trees.dialogue
import trees.inputs
import trees.robot_skills
import trees.selection
import trees.snap
import trees.task
from app.runtime.decision import DecisionTree, build_decision_layer, snapshot, watch
from app.sim.cell import Point, Say, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.session import simulated_session
from trees.base import CellBehaviour, init_blackboard
from trees.root import create_root

from .conftest import ROOT, small_tree_ports


def session(cell, script):
    operator = SimulatedOperator(cell, "right", PointingError.exact(), script, np.random.default_rng(0))
    return simulated_session(cell, operator)


def test_the_builder_gives_a_behaviour_tree_set_up_on_the_ports(cell):
    s = session(cell, [])
    assert isinstance(s.tree, py_trees.trees.BehaviourTree)
    assert not s.tree.visitors  # nobody watches it yet: no visits to record
    with pytest.raises(RuntimeError, match="nobody watches"):
        snapshot(s.tree, s.clock())
    visitor = watch(s.tree)
    assert s.tree.visitors == [visitor] and watch(s.tree) is visitor  # one, however many watch
    assert all(b.ports is s.ports for b in s.tree.root.iterate() if isinstance(b, CellBehaviour))
    again = build_decision_layer(cell, s.ports)  # a second build starts from a clean blackboard
    assert again.root is not s.tree.root


def test_snapshots_show_what_ran_this_tick_only(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.5)])
    shots = []
    watch(s.tree, lambda tree: shots.append(snapshot(tree, s.clock())))
    s.run_until(9.0)  # the pick takes its trajectories' time: over by then
    assert [shot.tick for shot in shots] == list(range(len(shots)))
    picked = next(i for i, shot in enumerate(shots) if any(n["name"] == "Robot pick" and n["ran"] for n in shot.nodes))
    later = shots[-1]  # the pick is over: its nodes did not run on the last tick, whatever their status
    nodes = {n["name"]: n for n in later.nodes}
    assert not nodes["Robot pick"]["ran"] and nodes["Inputs"]["ran"] and nodes["Idle"]["ran"]
    assert "Robot pick" not in later.text and "Idle" in later.text
    assert "Robot pick" in shots[picked].text
    race = next(n for n in later.nodes if n["name"] == "Race for object")
    assert race["kind"] == "parallel" and {n["parent"] for n in later.nodes if n["name"].startswith("Ask ")} >= {
        race["id"]
    }
    assert set(later.as_dict()) == {"t", "tick", "nodes", "text"}


def test_a_sink_given_to_the_observer_sees_what_ran_from_its_first_tick(cell):
    s = session(cell, [Say(0.0, "pick")])
    s.run_until(0.5)
    assert not s.tree.visitors  # ticked unwatched
    records = []
    s.observer.sinks.append(records.append)
    s.run_until(0.6)
    ran = {n["name"] for n in records[0].nodes if n["ran"]}
    assert {"Inputs", "Accept command"} <= ran and "Idle" not in ran  # the task under way, not idle


def test_every_behaviour_that_ran_says_why(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.5), Say(5.0, "place"), Point(5.3, "left_area", 2.5)])
    silent: set[str] = set()

    def check(tree):
        for node in tree.root.iterate():
            ran = node.id in tree.visitors[0].visited
            if ran and isinstance(node, CellBehaviour | trees.snap.RequestSnap) and not node.feedback_message:
                silent.add(node.name)

    watch(s.tree, check)
    s.run_until(12.0)
    assert not silent


def test_every_behaviour_documents_its_blackboard_keys():
    modules = (trees.inputs, trees.task, trees.dialogue, trees.selection, trees.robot_skills, trees.snap)
    classes = [c for m in modules for _, c in inspect.getmembers(m, inspect.isclass)
               if issubclass(c, py_trees.behaviour.Behaviour) and c.__module__ == m.__name__]  # fmt: skip
    assert len(classes) >= 20
    for c in classes:
        assert "Blackboard:" in (c.__doc__ or ""), f"{c.__name__} does not list its blackboard keys"
        for key in (*getattr(c, "reads", ()), *getattr(c, "writes", ())):
            assert key in c.__doc__ or key.rsplit("/", 1)[0] + "/*" in c.__doc__, f"{c.__name__}: {key} not listed"


def test_the_tree_renders_its_composites_with_their_children(cell):
    env = {**os.environ, "PYTHONIOENCODING": "utf-8"}
    text = {fmt: subprocess.run([sys.executable, "-m", "app", "tree", "--format", fmt], cwd=ROOT, env=env,
                                capture_output=True, text=True, encoding="utf-8", check=True).stdout
            for fmt in ("ascii", "unicode")}  # fmt: skip
    assert "├── " in text["unicode"] and "├" not in text["ascii"] and "Race for object" in text["unicode"]
    root = create_root(cell)
    lines = py_trees.display.ascii_tree(root).splitlines()
    race = next(i for i, line in enumerate(lines) if "Race for object" in line)
    assert lines[race].strip().startswith("/_/")  # a parallel
    assert "Ask gesture_object" in lines[race + 1] and "Ask speech_object" in lines[race + 2]
    give = next(i for i, line in enumerate(lines) if "What to give" in line)
    assert "Give held" in lines[give + 1]
    dot = py_trees.display.dot_tree(root).to_string()
    assert "Ask gesture_object" in dot and "Give chosen" in dot


def test_the_tree_picture_is_named_laid_out_across_and_explained(tmp_path):
    import re

    def app(*args):
        return subprocess.run([sys.executable, "-m", "app", "tree", *args], cwd=ROOT, capture_output=True, text=True,
                              encoding="utf-8", check=True)  # fmt: skip

    dot = app("--format", "dot").stdout
    assert dot.startswith("digraph decision_layer") and "pastafarianism" not in dot
    assert "rankdir=LR" in dot and "\u24c2" not in dot and '"(m) pick or explain"' in dot.replace("\\n", " ")
    assert "cluster_legend" in dot and all(f"legend_{k}" in dot for k in ("sequence", "selector", "parallel"))
    out = tmp_path / "tree.svg"
    app("--format", "svg", "--split", "--out", str(out))
    drawn = {p.name for p in tmp_path.glob("tree-*.svg")}
    flows = ["tree-give-flow.svg", "tree-pick-flow.svg", "tree-place-flow.svg", "tree-repeat-flow.svg",
             "tree-stop-guard.svg"]  # fmt: skip
    assert set(flows) | {"tree-choose-object.svg", "tree-choose-object-2.svg", "tree-select-area.svg"} <= drawn

    def width(svg):
        return float(re.search(r'<svg width="([0-9.]+)pt"', svg).group(1)) * 96 / 72  # px at 100 %

    overview = out.read_text()
    assert width(overview) <= 1920 and "Pick flow (+" in overview and "Race for object" not in overview
    pick = (tmp_path / "tree-pick-flow.svg").read_text().replace("&#45;", "-")
    assert "Legend" in pick and "tree-choose-object.svg" in pick  # the shared subtree folded, named where it is
    assert all(width((tmp_path / f).read_text()) <= 1920 for f in flows), [(f, width((tmp_path / f).read_text()))
                                                                             for f in flows]  # fmt: skip
    every = "".join((tmp_path / f).read_text() for f in drawn).replace("&#45;", "-")
    assert all(f in every for f in drawn - {"tree-stop-guard.svg", *flows}), drawn  # each picture named where folded
    chosen = (tmp_path / "tree-choose-object.svg").read_text()
    assert "Race for object" in chosen and "Ask gesture_object" in chosen


def test_tree_labels_break_between_words_and_mark_nothing_unexplained():
    """Found looking at tree.png: "holding_alr / eady", py_trees' "*" (its way of making dot
    names unique) and the synchronised parallels' lightning mark without a word in the legend."""
    from app.cell import CellConfig
    from app.cli.tree import LEGEND, _wrapped, readable
    from skills.clock import ManualClock
    from trees.root import create_root

    assert _wrapped('Say "holding_already"') == '"Say\\n\\"holding_already\\""'
    graph = readable(py_trees.display.dot_tree(create_root(CellConfig.load(ROOT / "config" / "cell.yaml"),
                                                           ManualClock())))  # fmt: skip
    labels = [n.get("label") or "" for n in graph.get_nodes()]
    assert not any("*" in label for label in labels)
    assert any("\u26a1" in label for label in labels)  # the synchronised parallels keep py_trees' mark ...
    assert any("\u26a1" in words for *_, words in LEGEND)  # ... and the legend says what it means


def test_the_decision_tree_ticks_as_py_trees_does():
    def small():
        return py_trees.composites.Sequence("s", memory=True, children=[
            py_trees.behaviours.StatusQueue("a", [Status.RUNNING, Status.SUCCESS], Status.SUCCESS),
            py_trees.behaviours.Success("b"),
        ])  # fmt: skip

    ours, theirs = DecisionTree(small()), py_trees.trees.BehaviourTree(small())
    for tree in (ours, theirs):
        tree.visitors.append(py_trees.visitors.SnapshotVisitor())
    seen = []
    for _ in range(3):
        ours.tick()
        theirs.tick()
        a = [(n.name, n.status, n.id in ours.visitors[0].visited) for n in ours.root.iterate()]
        b = [(n.name, n.status, n.id in theirs.visitors[0].visited) for n in theirs.root.iterate()]
        assert a == b
        seen.append(a)
    assert seen[0][0][1] is Status.RUNNING and seen[1][0][1] is Status.SUCCESS
    assert ours.count == theirs.count == 3


def test_the_answer_timeout_tick_by_tick(cell):
    from modalities.speech import Utterance
    from trees.dialogue import WaitForAnswer

    s = session(cell, [])  # its ports and blackboard
    bb = py_trees.blackboard.Client(name="test")
    for key in ("/inputs/utterance", "/task/failure"):
        bb.register_key(key=key, access=py_trees.common.Access.WRITE)
    timeout = cell.dialogue.confirm_timeout_s
    wait = WaitForAnswer("Yes or no?")
    wait.setup(ports=s.ports)
    statuses = []
    for tick in range(int(timeout) + 2):  # one tick a second, nothing said
        bb.set("/inputs/utterance", None)
        wait.tick_once()
        statuses.append(wait.status)
        assert wait.feedback_message, f"tick {tick}"
        s.clock.advance(1.0)
    assert statuses[: int(timeout)] == [Status.RUNNING] * int(timeout)
    assert statuses[int(timeout)] is Status.FAILURE and "no answer" in bb.get("/task/failure")
    wait.tick_once()  # started again: a new wait
    assert wait.status is Status.RUNNING
    bb.set("/inputs/utterance", Utterance("yes", answer="yes"))
    wait.tick_once()
    assert wait.status is Status.SUCCESS
    bb.set("/inputs/utterance", None)
    wait.tick_once()
    bb.set("/inputs/utterance", Utterance("no", answer="no"))
    wait.tick_once()
    assert wait.status is Status.FAILURE and "not confirmed" in bb.get("/task/failure")


# py_trees' own methods that DecisionTree.tick and FirstValidAnswer.tick mirror, as read when
# they were written (py-trees==2.6.0, pinned in pyproject.toml): sha256 of their source.
MIRRORED = {
    "py_trees.trees.BehaviourTree.tick": "11e6daec42c0ab53",
    "py_trees.composites.Parallel.tick": "90535c02a0d2850b",
    "py_trees.composites.Parallel.stop": "b2e1f37d16d36bb5",
}


def test_py_trees_is_the_pinned_version_whose_ticks_our_overrides_mirror():
    import hashlib
    import importlib.metadata
    import re

    pinned = re.search(r'"py-trees==([\d.]+)"', (ROOT / "pyproject.toml").read_text())
    assert pinned is not None, "pyproject.toml must pin py-trees exactly"
    assert importlib.metadata.version("py_trees") == pinned.group(1)
    for dotted, digest in MIRRORED.items():
        owner, method = dotted.rsplit(".", 1)
        module, cls = owner.rsplit(".", 1)
        source = inspect.getsource(getattr(getattr(__import__(module, fromlist=[cls]), cls), method))
        got = hashlib.sha256(source.encode()).hexdigest()[:16]
        assert got == digest, (
            f"{dotted} changed shape (sha256 {got}): read it against DecisionTree.tick (app/runtime/decision.py) "
            "and FirstValidAnswer.tick (trees/snap.py), then update MIRRORED"
        )


def test_the_key_tables_list_every_key_a_behaviour_of_the_tree_registers(cell):
    """The tables in trees/base.py (``/inputs/*``, ``/task/*``) and trees/snap.py (``/snap/*``)
    are checked against what the whole tree's behaviours register with py_trees: a key
    added to a behaviour and not to its table fails here."""
    import re

    from skills.clock import ManualClock

    root = create_root(cell, ManualClock())
    registered = set()
    for node in root.iterate():
        for client in [v for v in vars(node).values() if isinstance(v, py_trees.blackboard.Client)]:
            registered |= set(client.read) | set(client.write) | set(client.exclusive)
    tables = set()
    for module, prefix in ((trees.base, ""), (trees.snap, "/snap/")):  # snap's table names keys under /snap/
        for line in (module.__doc__ or "").splitlines():
            m = re.match(r"^(/?\w+/?\w*)\s{2,}", line)
            if m and m.group(1) not in ("key",) and not set(m.group(1)) <= {"="}:
                tables.add(prefix + m.group(1))
    assert len(registered) > 25
    missing = sorted(k for k in registered if k not in tables)
    assert not missing, f"registered by behaviours, not in the key tables: {missing}"
    stale = sorted(k for k in tables if k not in registered)
    assert not stale, f"in the key tables, registered by no behaviour: {stale}"


def test_a_behaviour_reads_and_writes_only_the_keys_it_registered():
    """``CellBehaviour.read`` and ``write`` are py_trees' attribute access: the same checks as
    ``Client.get`` and ``set``, which they equal for a key with no nested attribute (no
    dot: none of trees.keys has one)."""
    import trees.keys

    class Reader(CellBehaviour):
        reads = (trees.keys.TASK_COMMAND,)
        writes = (trees.keys.TASK_FAILURE,)

        def update(self) -> Status:
            return Status.SUCCESS

    py_trees.blackboard.Blackboard.clear()
    init_blackboard()
    b = Reader("reader")
    b.write(trees.keys.TASK_FAILURE, "Sorry.")
    assert b.read(trees.keys.TASK_FAILURE) == b.bb.get(trees.keys.TASK_FAILURE) == "Sorry."
    assert py_trees.blackboard.Blackboard.storage[trees.keys.TASK_FAILURE] == "Sorry."
    assert b.read(trees.keys.TASK_COMMAND) is None
    with pytest.raises(AttributeError, match="does not have write access"):
        b.write(trees.keys.TASK_COMMAND, "pick")  # registered to read only
    with pytest.raises(AttributeError, match="does not have read/write access"):
        b.read(trees.keys.TASK_GROUP)  # not registered
    keys = [v for k, v in vars(trees.keys).items() if k.isupper() and isinstance(v, str)]
    assert len(keys) > 25 and not [k for k in keys if "." in k]


def test_blackboard_keys_are_named_once_as_constants():
    """No key is spelled out anywhere but ``trees/keys.py``: a string (or an f-string) that
    is a blackboard key in the decision layer or its builder is a constant of that module."""
    import ast
    import re

    key = re.compile(r"/(inputs|task|snap)/\w*")
    for path in [*(ROOT / "trees").glob("*.py"), ROOT / "app" / "runtime" / "decision.py"]:
        if path.name == "keys.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            text = None
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                text = node.value
            elif isinstance(node, ast.JoinedStr) and node.values and isinstance(node.values[0], ast.Constant):
                text = str(node.values[0].value)
            if text is not None and key.fullmatch(text.split("{")[0]) and " " not in text:
                raise AssertionError(f"{path.relative_to(ROOT)}:{node.lineno}: {text!r}: use trees.keys")


def test_the_stop_guard_pre_empts_a_running_flow_tick_by_tick(cell):
    """A three-node tree, as py_trees tests its own: the stop guard first among the
    priorities, a flow that runs; the utterance written straight to the blackboard."""
    from modalities.speech import UtteranceParser
    from trees.keys import INPUTS_UTTERANCE, TASK_COMMAND
    from trees.root import stop_guard

    ports, writer = small_tree_ports(cell, INPUTS_UTTERANCE, TASK_COMMAND)
    events = ports.events
    guard, flow = stop_guard(), py_trees.behaviours.Running("flow")
    root = py_trees.composites.Selector("priorities", memory=False, children=[guard, flow])
    for node in root.iterate():
        node.setup(ports=ports)
    stop_heard, stop = guard.children
    parse = UtteranceParser(cell)

    writer.set(INPUTS_UTTERANCE, None)
    writer.set(TASK_COMMAND, "pick")
    root.tick_once()
    assert (root.status, guard.status, stop_heard.status, stop.status, flow.status) == (
        Status.RUNNING, Status.FAILURE, Status.FAILURE, Status.INVALID, Status.RUNNING)  # fmt: skip

    writer.set(INPUTS_UTTERANCE, parse.heard("stop", None, 0.0))
    root.tick_once()
    assert (root.status, guard.status, stop_heard.status, stop.status, flow.status) == (
        Status.SUCCESS, Status.SUCCESS, Status.SUCCESS, Status.SUCCESS, Status.INVALID)  # fmt: skip
    assert writer.get(TASK_COMMAND) is None  # the task dropped
    assert [e.fields.get("stop") for e in events.of("decision")] == [True]

    writer.set(INPUTS_UTTERANCE, parse.heard("the weather is nice", None, 0.0))
    root.tick_once()
    assert (guard.status, stop_heard.status, flow.status) == (Status.FAILURE, Status.FAILURE, Status.RUNNING)


def test_only_the_task_s_flow_is_ticked_and_none_while_idle_tick_by_tick(cell):
    """The task flows of ``create_root`` with stand-in flows, as py_trees tests its own:
    idle, the guard fails and no flow is ticked; with a task, the flows are tried in order
    until the one whose command it is; the task ended, every flow is stopped again."""
    from trees.keys import TASK_COMMAND
    from trees.root import flow, flows, task_flows

    assert [f.name for f in flows(create_root(cell))] == ["Stop guard", "Pick flow", "Place flow", "Give flow",
                                                          "Repeat flow"]  # fmt: skip
    ports, writer = small_tree_ports(cell, TASK_COMMAND)
    pick, place = (
        flow("pick", py_trees.behaviours.Running("picking")),
        flow("place", py_trees.behaviours.Running("placing")),
    )
    root = task_flows(pick, place)
    for node in root.iterate():
        node.setup(ports=ports)
    task, which = root.children

    def statuses():
        return (root.status, task.status, which.status, pick.status, pick.children[0].status, place.status,
                place.children[0].status)  # fmt: skip

    root.tick_once()
    assert statuses() == (Status.FAILURE, Status.FAILURE, Status.INVALID, Status.INVALID, Status.INVALID,
                          Status.INVALID, Status.INVALID)  # fmt: skip
    assert task.feedback_message == "no task" and task.condition_false
    writer.set(TASK_COMMAND, "place")
    root.tick_once()
    assert statuses() == (Status.RUNNING, Status.SUCCESS, Status.RUNNING, Status.FAILURE, Status.FAILURE,
                          Status.RUNNING, Status.SUCCESS)  # fmt: skip
    root.tick_once()  # the same: the place flow runs on, the pick flow's guard said no again
    assert statuses() == (Status.RUNNING, Status.SUCCESS, Status.RUNNING, Status.FAILURE, Status.FAILURE,
                          Status.RUNNING, Status.SUCCESS)  # fmt: skip
    writer.set(TASK_COMMAND, None)  # the task ended
    root.tick_once()
    assert statuses() == (Status.FAILURE, Status.FAILURE, Status.INVALID, Status.INVALID, Status.INVALID,
                          Status.INVALID, Status.INVALID)  # fmt: skip
