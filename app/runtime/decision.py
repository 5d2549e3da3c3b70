"""The one builder of the decision layer, and the one snapshot format of what it did.

:func:`build_decision_layer` clears and initialises the blackboard once, builds the tree of
:func:`trees.root.create_root`, wraps it in a ``py_trees.trees.BehaviourTree`` and
sets it up on the cell's ports. The simulated session, the live run and the ROS decision node
all use it, and tick it with ``tree.tick()``; whatever watches a tick (the terminal, the ROS
``~tree`` topic, a viewer, a recording) attaches with :func:`watch` (which gives the tree its
``SnapshotVisitor``) and reads :func:`snapshot` after each tick.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import py_trees
from py_trees.behaviour import Behaviour

from app.cell import CellConfig
from trees.base import init_blackboard
from trees.keys import TASK_COMMAND, TASK_NEXT
from trees.ports import CellPorts
from trees.root import create_root
from trees.snap import snap_blackboard


def still_going(ports: CellPorts) -> list[str]:
    """What the decision layer still does or waits for, in words (empty: nothing): the robot
    moving, a task under way (a question asked included), a queued command, utterances
    heard and not yet taken. A session that ends while any holds cuts the operator off."""
    storage = py_trees.blackboard.Blackboard.storage
    task, queued, heard = storage.get(TASK_COMMAND), storage.get(TASK_NEXT), len(ports.inputs.utterances)
    going = ["the robot moves"] if ports.robot.state.busy else []
    going += [f"task {task!r}"] if task is not None else []
    going += [f"{queued.command!r} waits"] if queued is not None else []
    return going + ([f"{heard} utterance(s) not taken"] if heard else [])


class DecisionTree(py_trees.trees.BehaviourTree):
    """py_trees' ``BehaviourTree``, ticked the same way, less one empty pass: after each tick
    py_trees walks the whole tree for its "full" visitors even when none is attached, which
    costs 40 % of a simulated session's time with this tree (about 130 nodes). With a full
    visitor attached, the tick is py_trees' own."""

    def tick(
        self,
        pre_tick_handler: Callable[[py_trees.trees.BehaviourTree], None] | None = None,
        post_tick_handler: Callable[[py_trees.trees.BehaviourTree], None] | None = None,
    ) -> None:
        if any(v.full for v in self.visitors):
            return super().tick(pre_tick_handler, post_tick_handler)
        for handler in (pre_tick_handler, *self.pre_tick_handlers):
            if handler is not None:
                handler(self)
        for visitor in self.visitors:
            visitor.initialise()
        for node in self.root.tick():
            for visitor in self.visitors:
                node.visit(visitor)
        for visitor in self.visitors:
            visitor.finalise()
        for handler in (*self.post_tick_handlers, post_tick_handler):
            if handler is not None:
                handler(self)
        self.count += 1
        return None


def build_decision_layer(cell: CellConfig, ports: CellPorts) -> py_trees.trees.BehaviourTree:
    """The decision layer for ``cell``, set up on ``ports`` (raises
    :class:`~trees.errors.TreeSetupError` when a port a behaviour needs is missing)."""
    py_trees.blackboard.Blackboard.clear()
    init_blackboard()
    snap_blackboard("decision layer")
    tree = DecisionTree(create_root(cell, ports.clock))
    tree.setup(ports=ports, snap_servers=ports.snap_servers)
    return tree


def watch(
    tree: py_trees.trees.BehaviourTree, handler: Callable[[py_trees.trees.BehaviourTree], None] | None = None
) -> py_trees.visitors.SnapshotVisitor:
    """What ran on each tick made readable (:func:`snapshot`): the tree's ``SnapshotVisitor``,
    attached now when it has none, and ``handler``, when given, called after every tick (a
    post-tick handler). Watch before the ticks that are read; a tree that nobody watches ticks
    without one (its visits are 3 % of a simulated session)."""
    visitor = next((v for v in tree.visitors if isinstance(v, py_trees.visitors.SnapshotVisitor)), None)
    if visitor is None:
        visitor = py_trees.visitors.SnapshotVisitor()
        tree.visitors.append(visitor)
    if handler is not None:
        tree.add_post_tick_handler(handler)
    return visitor


@dataclass(frozen=True)
class TreeSnapshot:
    """The tree after one tick.

    Attributes:
        t: the cell's clock at the tick, seconds.
        tick: the tree's tick count.
        nodes: every node, in depth-first order: ``id``, ``name``, ``kind`` (``sequence``,
            ``selector``, ``parallel``, ``decorator`` or ``behaviour``), ``memory``,
            ``parent`` (an id or None), ``status``, ``feedback``, and ``ran`` (ticked this tick).
        text: the unicode rendering of what ran this tick, with statuses and feedback.
    """

    t: float
    tick: int
    nodes: tuple[dict[str, Any], ...]
    text: str

    def as_dict(self) -> dict[str, Any]:
        return {"t": self.t, "tick": self.tick, "nodes": list(self.nodes), "text": self.text}


def snapshot(tree: py_trees.trees.BehaviourTree, t: float) -> TreeSnapshot:
    """What the tree did on its last tick, from its ``SnapshotVisitor`` (:func:`watch`).

    Raises:
        RuntimeError: nobody watches the tree (a reader that did not call :func:`watch`).
    """
    visitor = next((v for v in tree.visitors if isinstance(v, py_trees.visitors.SnapshotVisitor)), None)
    if visitor is None:
        raise RuntimeError("snapshot of a tree nobody watches: call watch(tree) before its ticks")
    ran = visitor.visited
    nodes = tuple(
        {
            "id": str(node.id),
            "name": node.name,
            "kind": kind(node),
            "memory": bool(getattr(node, "memory", False)),
            "parent": str(node.parent.id) if node.parent is not None else None,
            "status": node.status.value,
            "feedback": node.feedback_message,
            "ran": node.id in ran,
        }
        for node in tree.root.iterate()
    )
    text = py_trees.display.unicode_tree(
        tree.root, show_only_visited=True, show_status=True, visited=ran, previously_visited=visitor.previously_visited
    )
    return TreeSnapshot(round(t, 4), tree.count, nodes, text)


def kind(node: Behaviour) -> str:
    """The node's kind, as py_trees' display draws it."""
    if isinstance(node, py_trees.composites.Parallel):
        return "parallel"
    if isinstance(node, py_trees.decorators.Decorator):
        return "decorator"
    if isinstance(node, py_trees.composites.Sequence):
        return "sequence"
    if isinstance(node, py_trees.composites.Selector):
        return "selector"
    return "behaviour"
