"""What one tick looked like from outside the tree: the one record that the live viewer shows
and a session recording keeps.

:class:`SessionObserver` is a post-tick handler (and an event listener). After every tick it
builds a :class:`TickRecord` from the tree's snapshot (:func:`app.runtime.decision.snapshot`),
the blackboard keys that changed, the lines said since the last tick and the workplane map
(board, areas, detections, every person's gesture points per arm, the operator, the selected
target), and hands it to its sinks (the viewer, the recorder). Identity travels with the data:
a node is named by its path of names from the root (``Cell/Task/Pick/...``), a gesture by person
and arm, a detection by instance and class.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import py_trees

from app.cell import CellConfig
from app.runtime.decision import TreeSnapshot, snapshot, watch
from app.runtime.narration import in_words
from skills.clock import Clock
from skills.events import Event, EventLog
from skills.robot import ArmPose
from skills.snap.inputs import SnapInputs

BLACKBOARD_PREFIXES = ("/inputs/", "/task/", "/snap/")
GESTURES_FRESH_S = 1.0  # a gesture point older than this is no longer drawn
PEOPLE_FRESH_S = 10.0  # a person last seen longer ago is no longer drawn (a simulated camera rests with the arms)


def jsonable(value: Any, digits: int = 4) -> Any:
    """``value`` as plain JSON (dataclasses and named tuples as objects, enums by value, floats
    rounded to ``digits``, non-finite floats as None, anything else by ``str``)."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return round(value, digits) if math.isfinite(value) else None
    if isinstance(value, enum.Enum):
        return jsonable(value.value, digits)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name), digits) for f in dataclasses.fields(value)}
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        return {k: jsonable(v, digits) for k, v in zip(value._fields, value, strict=True)}
    if isinstance(value, Mapping):
        return {str(k): jsonable(v, digits) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [jsonable(v, digits) for v in value]
    if hasattr(value, "tolist"):
        return jsonable(value.tolist(), digits)
    return str(value)


def with_paths(snap: TreeSnapshot) -> list[dict[str, Any]]:
    """The snapshot's nodes, parents before children (the root first, siblings in order),
    each with its ``path`` of names from the root (``#2`` marks the second sibling of a name):
    stable across builds of the same tree, unlike py_trees' ids."""
    children: dict[str | None, list[dict[str, Any]]] = {}
    for node in snap.nodes:  # py_trees iterates children before their parent; siblings in order
        children.setdefault(node["parent"], []).append(node)
    ordered: list[dict[str, Any]] = []

    def visit(parent: str | None, prefix: str) -> None:
        seen: dict[str, int] = {}
        for node in children.get(parent, []):
            n = seen[node["name"]] = seen.get(node["name"], 0) + 1
            name = node["name"] if n == 1 else f"{node['name']}#{n}"
            path = f"{prefix}/{name}" if prefix else name
            ordered.append({**node, "path": path})
            visit(node["id"], path)

    visit(None, "")
    return ordered


@dataclass(frozen=True)
class TickRecord:
    """One tick, seen from outside.

    Attributes:
        t: the cell's clock, seconds; ``tick``: the tree's tick count.
        nodes: the snapshot's nodes, parents first, each with its ``path`` (:func:`with_paths`).
        said: lines said since the previous tick, in order.
        events: every event since the previous tick (``t``, ``kind`` and its fields).
        blackboard: the keys (under ``/inputs/``, ``/task/``, ``/snap/``) whose value changed
            since the previous tick, as JSON.
        scene: the workplane map (see :meth:`SessionObserver.scene`).
        health: perception's counters (``frames``, ``hits``, ``drops`` by reason), when the
            session has a perception pipeline.
    """

    t: float
    tick: int
    nodes: list[dict[str, Any]]
    said: list[str]
    events: list[dict[str, Any]]
    blackboard: dict[str, Any]
    scene: dict[str, Any]
    health: dict[str, Any]


@dataclass
class SessionObserver:
    """Builds a :class:`TickRecord` after every tick and gives it to each of ``sinks``; every
    event goes to ``event_sinks`` as it is recorded. Attach with :meth:`attach`. ``perception``
    (a :class:`~skills.perception.PerceptionPipeline`) gives the health counters, ``arm`` (a
    robot port's :meth:`~skills.robot.ShowsArm.arm_pose`) where the arm is."""

    cell: CellConfig
    clock: Clock
    inputs: SnapInputs
    perception: Any = None
    arm: Callable[[], ArmPose] | None = None
    sinks: list[Callable[[TickRecord], None]] = field(default_factory=list)
    event_sinks: list[Callable[[Event], None]] = field(default_factory=list)
    _said: list[str] = field(default_factory=list)
    _events: list[dict[str, Any]] = field(default_factory=list)
    _shape: list[tuple[Any, dict[str, Any]]] = field(default_factory=list)
    _blackboard: dict[str, Any] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    @functools.cached_property
    def _camera_xy(self) -> list[float]:
        """Where the camera stands over the workplane (x, y): the cell file's, read once."""
        xy: list[float] = self.cell.camera.camera_from_workplane.inverse().translation[:2].tolist()
        return xy

    def attach(self, tree: py_trees.trees.BehaviourTree, events: EventLog) -> SessionObserver:
        tree.add_pre_tick_handler(self.before_tick)
        tree.add_post_tick_handler(self.after_tick)
        events.listeners.append(self.on_event)
        return self

    def on_event(self, event: Event) -> None:
        if self.sinks:
            with self._lock:
                self._events.append({**jsonable(event.as_dict()), "words": in_words(event)})
                if event.kind == "said":
                    self._said.append(str(event.fields.get("text", "")))
        for sink in self.event_sinks:
            sink(event)

    def before_tick(self, tree: py_trees.trees.BehaviourTree) -> None:
        """With a sink to give ticks to, the tree is watched from this tick on (:func:`watch`)."""
        if self.sinks:
            watch(tree)

    def after_tick(self, tree: py_trees.trees.BehaviourTree) -> None:
        if not self.sinks:
            return
        now = self.clock()
        nodes = self.nodes(tree, now)
        with self._lock:
            said, self._said, events, self._events = self._said, [], self._events, []
        record = TickRecord(round(now, 4), tree.count, nodes, said, events, self.blackboard_changes(),
                            self.scene(now), self.health())  # fmt: skip
        for sink in self.sinks:
            sink(record)

    def nodes(self, tree: py_trees.trees.BehaviourTree, now: float) -> list[dict[str, Any]]:
        """The snapshot's nodes with their paths (:func:`with_paths`). The tree's shape is
        read once (its first snapshot); each tick reads only every node's status, feedback and
        whether it ran, from the same ``SnapshotVisitor``."""
        if not self._shape:
            by_id = {str(node.id): node for node in tree.root.iterate()}
            self._shape = [(by_id[n["id"]], n) for n in with_paths(snapshot(tree, now))]
        ran = watch(tree).visited
        return [{**fixed, "status": node.status.value, "feedback": node.feedback_message, "ran": node.id in ran,
                 "false": node.status is py_trees.common.Status.FAILURE and getattr(node, "condition_false", False)}
                for node, fixed in self._shape]  # fmt: skip

    def blackboard_changes(self) -> dict[str, Any]:
        """The decision layer's keys whose JSON value changed since the last call."""
        changed = {}
        for key, value in sorted(py_trees.blackboard.Blackboard.storage.items()):
            if not key.startswith(BLACKBOARD_PREFIXES):
                continue
            as_json = jsonable(value)
            if key not in self._blackboard or self._blackboard[key] != as_json:
                self._blackboard[key] = changed[key] = as_json
        return changed

    def health(self) -> dict[str, Any]:
        p = self.perception
        if p is None:
            return {}
        refinery = p.refinery
        return {"frames": p.frames, "hits": refinery.hits,
                "drops": {reason.name.lower(): n for reason, n in sorted(refinery.drops.items(), key=str)}}  # fmt: skip

    def scene(self, now: float) -> dict[str, Any]:
        """The workplane map at ``now`` (workplane frame, metres): ``board`` (width, height),
        ``areas``, ``detections`` (id, class, x, y, score), ``gestures`` (per person and arm:
        the buffered hits, their mean, the stability radius), ``operator`` (a person id or
        None), ``selected`` (the task's object or place: id, x, y) and ``arm`` (where the
        robot's arm is, when its port tells: ``links`` [x, y, z] from the base out to the point
        between the fingertips, ``opening`` m, ``holding``; else None), ``people`` (each person
        perception saw in the last ``PEOPLE_FRESH_S``: id, where they stood last, whether they are
        the operator: a bystander's keypoints come only every few frames) and
        ``camera`` (the camera's x, y: its side of the board)."""
        detections = [{"id": d.instance_id, "class": d.class_id, "x": d.p_workplane[0], "y": d.p_workplane[1],
                       "score": d.score} for d in self.inputs.detections(now)]  # fmt: skip
        gestures = [
            {"person": p.person_id, "arm": p.arm, "mean": list(p.p_workplane[:2]), "radius": self.cell.snap.radius_m,
             "hits": [list(h[:2]) for h in p.hits_workplane]}
            for p in sorted(self.inputs.latest_gestures(since=now - GESTURES_FRESH_S, everyone=True),
                            key=lambda p: (p.person_id, p.arm))
        ]  # fmt: skip
        storage = py_trees.blackboard.Blackboard.storage
        selected = [_selected(storage.get(f"/task/{k}"), k) for k in ("object", "place")]
        return jsonable({
            "board": list(self.cell.board.size),
            "areas": [{"id": a.id, "center": list(a.center), "size": list(a.size)} for a in self.cell.areas.values()],
            "detections": detections,
            "gestures": gestures,
            "operator": self.inputs.operator,
            "selected": [s for s in selected if s is not None],
            "arm": _arm(self.arm()) if self.arm is not None else None,
            "people": self.people(now),
            "camera": self._camera_xy,
        })  # fmt: skip

    def people(self, now: float) -> list[dict[str, Any]]:
        """Where each person perception saw last stands (workplane x, y), and who is the operator."""
        if self.perception is None:
            return []
        operator = self.inputs.operator
        return [{"person": i, "x": p.xy_workplane[0], "y": p.xy_workplane[1], "operator": i == operator}
                for i, (t, p) in sorted(self.perception.seen.items())
                if now - t <= PEOPLE_FRESH_S and p.xy_workplane is not None]  # fmt: skip


def _arm(pose: ArmPose) -> dict[str, Any]:
    return {"links": [list(p) for p in pose.links], "opening": pose.opening_m, "holding": pose.holding}


def _selected(result: Any, role: str) -> dict[str, Any] | None:
    """A snap result on the blackboard as the map draws it."""
    p = getattr(result, "p_workplane", None)
    if p is None:
        return None
    return {"role": role, "id": getattr(result, "target_id", None), "x": p[0], "y": p[1]}
