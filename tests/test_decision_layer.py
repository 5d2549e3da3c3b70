"""The one builder of the decision layer: a py_trees BehaviourTree, its snapshots, and how it
renders."""

import inspect
import os
import subprocess
import sys

import numpy as np
import py_trees
from py_trees.common import Status

import trees.dialogue
import trees.inputs
import trees.robot_skills
import trees.selection
import trees.snap
import trees.task
from app.runtime.decision import DecisionTree, build_decision_layer, snapshot
from app.sim.cell import Point, Say, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.session import simulated_session
from trees.base import CellBehaviour
from trees.root import create_root

from .conftest import ROOT


def session(cell, script):
    operator = SimulatedOperator(cell, "right", PointingError.exact(), script, np.random.default_rng(0))
    return simulated_session(cell, operator)


def test_the_builder_gives_a_behaviour_tree_set_up_on_the_ports(cell):
    s = session(cell, [])
    assert isinstance(s.tree, py_trees.trees.BehaviourTree)
    assert any(isinstance(v, py_trees.visitors.SnapshotVisitor) for v in s.tree.visitors)
    assert all(b.ports is s.ports for b in s.tree.root.iterate() if isinstance(b, CellBehaviour))
    again = build_decision_layer(cell, s.ports)  # a second build starts from a clean blackboard
    assert again.root is not s.tree.root


def test_snapshots_show_what_ran_this_tick_only(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.5)])
    shots = []
    s.tree.add_post_tick_handler(lambda tree: shots.append(snapshot(tree, s.clock())))
    s.run_until(6.0)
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


def test_every_behaviour_that_ran_says_why(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.5), Say(5.0, "place"), Point(5.3, "left_area", 2.5)])
    silent: set[str] = set()

    def check(tree):
        for node in tree.root.iterate():
            ran = node.id in tree.visitors[0].visited
            if ran and isinstance(node, CellBehaviour | trees.snap.RequestSnap) and not node.feedback_message:
                silent.add(node.name)

    s.tree.add_post_tick_handler(check)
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
    flows = sorted(p.name for p in tmp_path.glob("tree-*.svg"))
    assert flows == ["tree-give-flow.svg", "tree-pick-flow.svg", "tree-place-flow.svg", "tree-repeat-flow.svg",
                     "tree-stop-guard.svg"]  # fmt: skip
    overview = out.read_text()
    width = float(re.search(r'<svg width="([0-9.]+)pt"', overview).group(1)) * 96 / 72  # px at 100 %
    assert width <= 1920 and "Pick flow (+" in overview and "Race for object" not in overview
    pick = (tmp_path / "tree-pick-flow.svg").read_text()
    assert "Race for object" in pick and "Ask gesture_object" in pick and "Legend" in pick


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
