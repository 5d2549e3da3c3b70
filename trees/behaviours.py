"""The decision layer's behaviours. They are thin: they read the blackboard, send to a port,
poll it and cancel it; the work happens behind the ports.

Blackboard keys (see also ``trees/snap.py`` for ``/snap/*``):

====================  =====================================================================
key                   meaning
====================  =====================================================================
/inputs/utterance     the utterance heard this tick (consumed once), or None
/inputs/detections    the filtered detections, latest
/inputs/robot         the robot's :class:`~skills.robot.RobotState`, latest
/inputs/gestures      arm -> the newest :class:`~modalities.refinery.GesturePoint` (fresh ones)
/task/command         the command being carried out (pick, place, give, repeat) or None
/task/group           a class or group named with the command, or None
/task/area            an area named with the command, or None
/task/object          the selected object (:class:`~skills.snap.goal.SnapResult`)
/task/place           the selected place area (:class:`~skills.snap.goal.SnapResult`)
/task/carried         the class id of the object being carried (for what is said)
/task/failure         the sentence to say when the task fails, or None
/task/next            a command heard while busy (an Utterance), started when the task ends
====================  =====================================================================
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import py_trees
from py_trees.common import Access, Status

from modalities.cell import classes_of
from skills.placement import free_spot
from skills.robot import SkillStatus
from skills.snap.goal import SnapResult, TargetType
from trees.errors import TreeSetupError
from trees.ports import CellPorts

TASK_KEYS = ("command", "group", "area", "object", "place", "carried", "failure")
COMMANDS = ("pick", "place", "give", "repeat")


class CellBehaviour(py_trees.behaviour.Behaviour):
    """A behaviour with the cell's ports (from ``setup(ports=...)``) and blackboard keys."""

    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()

    def __init__(self, name: str) -> None:
        super().__init__(name=name)
        self.ports: CellPorts | None = None
        self.bb = self.attach_blackboard_client(name=name)
        for key in self.reads:
            self.bb.register_key(key=key, access=Access.READ)
        for key in self.writes:
            self.bb.register_key(key=key, access=Access.WRITE)

    def setup(self, **kwargs: Any) -> None:
        ports = kwargs.get("ports")
        if not isinstance(ports, CellPorts):
            raise TreeSetupError(f"{self.name}: setup() needs ports=CellPorts(...), got {type(ports).__name__}")
        self.ports = ports

    @property
    def p(self) -> CellPorts:
        assert self.ports is not None, f"{self.name}: setup() was not called"
        return self.ports

    def fail(self, sentence: str) -> Status:
        """FAILURE, with ``sentence`` to be said (``/task/failure``)."""
        self.bb.set("/task/failure", sentence)
        self.feedback_message = sentence
        return Status.FAILURE


def init_blackboard() -> py_trees.blackboard.Client:
    """Every key of the decision layer, set to its empty value."""
    client = py_trees.blackboard.Client(name="init")
    empty: dict[str, Any] = {"/inputs/detections": [], "/inputs/gestures": {}}
    for key in (
        "/inputs/utterance",
        "/inputs/detections",
        "/inputs/robot",
        "/inputs/gestures",
        "/task/next",
        *(f"/task/{k}" for k in TASK_KEYS),
    ):
        client.register_key(key=key, access=Access.WRITE)
        client.set(key, empty.get(key))
    return client


# -- data gathering ----------------------------------------------------------------------------
class GatherInputs(CellBehaviour):
    """Copies the ports' latest values to the blackboard: the next utterance (consumed once),
    the filtered detections, the fresh gesture points and the robot's state. Always SUCCESS."""

    writes = ("/inputs/utterance", "/inputs/detections", "/inputs/robot", "/inputs/gestures")

    def update(self) -> Status:
        p = self.p
        heard = p.utterances.pop()
        self.bb.set("/inputs/utterance", None if heard is None else heard[1])
        now = p.clock()
        self.bb.set("/inputs/detections", p.inputs.detections(now))
        stale = p.cell.gesture.stale_after_s
        fresh = {arm: g for arm, g in p.inputs.latest_gestures().items() if now - g.stamp <= stale}
        self.bb.set("/inputs/gestures", fresh)
        p.robot.poll()
        self.bb.set("/inputs/robot", p.robot.state)
        self.feedback_message = f"heard: {heard[1].text!r}" if heard else ""
        return Status.SUCCESS


class AcceptCommand(CellBehaviour):
    """When no task runs, a heard command becomes the task (with the class or area said with
    it); anything else heard while idle is answered with "not understood". A command heard
    while a task runs waits in ``/task/next`` (the latest one; said aloud) and starts when the
    task ends: an operator says "place" while the robot is still picking. Only "stop"
    interrupts. Always SUCCESS."""

    reads = ("/inputs/utterance",)
    writes = (*(f"/task/{k}" for k in TASK_KEYS), "/task/next")

    def update(self) -> Status:
        u = self.bb.get("/inputs/utterance")
        if u is not None and u.command == "stop":
            return Status.SUCCESS
        busy_with = self.bb.get("/task/command")
        if busy_with is not None:
            if u is not None and u.command in COMMANDS:  # kept for later, and said
                self.bb.set("/task/next", u)
                self.p.events.record("decision", queued=u.command, busy_with=busy_with)
                self.p.speaker.say(self.p.cell.phrase("queued", command=u.command, current=busy_with))
            return Status.SUCCESS
        pending = self.bb.get("/task/next")
        if u is None or (u.command not in COMMANDS and pending is not None):
            if pending is None:
                return Status.SUCCESS
            u = pending
        self.bb.set("/task/next", None)
        if u.command in COMMANDS:
            for key in TASK_KEYS:
                self.bb.set(f"/task/{key}", None)
            self.bb.set("/task/command", u.command)
            self.bb.set("/task/group", u.object_class or u.group)
            self.bb.set("/task/area", u.area)
            self.p.events.record("decision", command=u.command, group=u.object_class or u.group, area=u.area)
            self.feedback_message = f"task: {u.command}"
        else:
            self.p.speaker.say(self.p.cell.phrase("not_understood", text=u.text))
        return Status.SUCCESS


# -- conditions --------------------------------------------------------------------------------
class StopRequested(CellBehaviour):
    """SUCCESS when "stop" (or a synonym) was heard this tick, else FAILURE."""

    reads = ("/inputs/utterance",)

    def update(self) -> Status:
        u = self.bb.get("/inputs/utterance")
        return Status.SUCCESS if u is not None and u.command == "stop" else Status.FAILURE


class CommandIs(CellBehaviour):
    """SUCCESS while the task is ``command``, else FAILURE."""

    reads = ("/task/command",)

    def __init__(self, command: str) -> None:
        self.command = command
        super().__init__(f"{command.capitalize()}?")

    def update(self) -> Status:
        return Status.SUCCESS if self.bb.get("/task/command") == self.command else Status.FAILURE


class IsHolding(CellBehaviour):
    """SUCCESS when the robot holds an object, else FAILURE."""

    reads = ("/inputs/robot",)

    def update(self) -> Status:
        state = self.bb.get("/inputs/robot")
        return Status.SUCCESS if state is not None and state.holding is not None else Status.FAILURE


class ObjectsSeen(CellBehaviour):
    """SUCCESS when something (of the task's group, if any) is detected; FAILURE with
    "No object seen." otherwise."""

    reads = ("/inputs/detections", "/task/group")
    writes = ("/task/failure",)

    def update(self) -> Status:
        detections = self.bb.get("/inputs/detections")
        group = self.bb.get("/task/group")
        if group is not None:
            wanted = classes_of(self.p.cell.classes, group)
            detections = [d for d in detections if d.class_id in wanted]
        if detections:
            return Status.SUCCESS
        return self.fail(self.p.cell.phrase("no_object_seen"))


# -- actions -----------------------------------------------------------------------------------
class Say(CellBehaviour):
    """Queues a feedback phrase (never waits for the voice). Always SUCCESS.

    Args:
        phrase: the key of the cell's feedback phrase.
        fields: reads the blackboard (a function of this behaviour) for the placeholders.
    """

    reads = ("/task/object", "/task/place", "/task/group", "/task/carried", "/task/failure", "/inputs/detections",
             "/inputs/robot")  # fmt: skip

    def __init__(self, phrase: str, fields: Callable[[CellBehaviour], dict[str, str]] | None = None) -> None:
        self.phrase = phrase
        self.fields = fields
        super().__init__(f'Say "{phrase}"')

    def update(self) -> Status:
        text = self.p.cell.phrase(self.phrase, **(self.fields(self) if self.fields else {}))
        self.p.speaker.say(text)
        self.feedback_message = text
        return Status.SUCCESS


class Prompt(CellBehaviour):
    """Asks for a target unless speech already named it.

    Objects: with a class named ("pick the big bolt"): "Point at the object." unless exactly
    one such object is seen; else by the cell's ``dialogue.prompt``: the list of what is
    seen, or "Point at the object.".
    Areas: "Point at the place area." unless an area was named. Always SUCCESS."""

    reads = ("/task/group", "/task/area", "/inputs/detections")

    def __init__(self, target: TargetType) -> None:
        self.target = target
        super().__init__(f"Prompt for {target.value}")

    def update(self) -> Status:
        cell = self.p.cell
        group = self.bb.get("/task/group")
        if self.target is TargetType.AREA:
            if self.bb.get("/task/area") is None:
                self.p.speaker.say(cell.phrase("point_at_area"))
        elif group is not None:
            wanted = classes_of(self.p.cell.classes, group)
            if sum(d.class_id in wanted for d in self.bb.get("/inputs/detections")) != 1:  # one: speech decides
                self.p.speaker.say(cell.phrase("point_at_object"))
        elif cell.dialogue.prompt == "list_objects":
            self.p.speaker.say(cell.phrase("i_see", **seen_objects(self)))
        else:
            self.p.speaker.say(cell.phrase("point_at_object"))
        return Status.SUCCESS


class SayFailure(CellBehaviour):
    """Says ``/task/failure`` (or a generic sentence). Always SUCCESS."""

    reads = ("/task/failure",)

    def update(self) -> Status:
        sentence = self.bb.get("/task/failure") or self.p.cell.phrase("failed", reason="unknown")
        self.p.speaker.say(sentence)
        self.p.events.record("error", message=sentence)
        return Status.SUCCESS


class RepeatLast(CellBehaviour):
    """Says the last line again, or that there is none. Always SUCCESS."""

    def update(self) -> Status:
        last = self.p.speaker.last
        self.p.speaker.say(last if last is not None else self.p.cell.phrase("nothing_to_repeat"))
        return Status.SUCCESS


class EndTask(CellBehaviour):
    """Clears ``/task/*``: the tree is idle again. Always SUCCESS."""

    writes = tuple(f"/task/{k}" for k in TASK_KEYS)
    reads = ("/task/command",)

    def __init__(self, name: str = "End task", *, ok: bool = True) -> None:
        self.ok = ok
        super().__init__(name)

    def update(self) -> Status:
        self.p.events.record("decision", done=self.bb.get("/task/command"), ok=self.ok)
        for key in TASK_KEYS:
            self.bb.set(f"/task/{key}", None)
        return Status.SUCCESS


class StopEverything(CellBehaviour):
    """The stop guard's action: robot stop, every snap goal cancelled, the speech queue
    cleared, the task (and a command waiting) dropped, then "Stop received. Task aborted."
    Always SUCCESS."""

    writes = (*(f"/task/{k}" for k in TASK_KEYS), "/task/next")

    def update(self) -> Status:
        p = self.p
        p.robot.stop()
        for server in p.snap_servers.values():
            server.cancel()
        p.speaker.stop()
        p.utterances.clear()
        for key in (*TASK_KEYS, "next"):
            self.bb.set(f"/task/{key}", None)
        p.events.record("decision", stop=True)
        p.speaker.say(p.cell.phrase("stopped"))
        return Status.SUCCESS


class PrepareSelection(CellBehaviour):
    """Writes the snap request (target type, the task's group and area) to ``/snap/*``."""

    reads = ("/task/group", "/task/area")
    writes = ("/snap/target", "/snap/group", "/snap/area")

    def __init__(self, target: TargetType) -> None:
        self.target = target
        super().__init__(f"Ask for {target.value}")

    def update(self) -> Status:
        self.bb.set("/snap/target", self.target)
        self.bb.set("/snap/group", self.bb.get("/task/group") if self.target is TargetType.OBJECT else None)
        self.bb.set("/snap/area", self.bb.get("/task/area") if self.target is TargetType.AREA else None)
        return Status.SUCCESS


class TakeSelection(CellBehaviour):
    """Moves the snap answer to ``/task/object`` or ``/task/place``; FAILURE (with the
    reasons) when the selection failed."""

    reads = ("/snap/result", "/snap/server", "/snap/failure")
    writes = ("/task/object", "/task/place", "/task/failure")

    def __init__(self, into: str) -> None:
        self.into = into
        super().__init__(f"Take {into}")

    def update(self) -> Status:
        result: SnapResult | None = self.bb.get("/snap/result")
        if result is None:
            reason = self.bb.get("/snap/failure") or "no selection"
            return self.fail(self.p.cell.phrase("failed", reason=reason))
        self.bb.set(f"/task/{self.into}", result)
        self.p.events.record(
            "snap", target=result.target_id, target_type=result.target.value, cls=result.class_id,
            server=self.bb.get("/snap/server"), confidence=round(result.confidence, 3), fallback=result.fallback,
        )  # fmt: skip
        return Status.SUCCESS


class NoteCarried(CellBehaviour):
    """Remembers the class of the held object in ``/task/carried`` (so that "Placed the big
    bolt" can be said after the gripper opened). Always SUCCESS."""

    reads = ("/inputs/robot", "/task/object")
    writes = ("/task/carried",)

    def update(self) -> Status:
        self.bb.set("/task/carried", held_class(self))
        return Status.SUCCESS


class WaitForAnswer(CellBehaviour):
    """SUCCESS on "yes"; FAILURE on "no" or when no answer comes within the timeout."""

    reads = ("/inputs/utterance",)
    writes = ("/task/failure",)

    def initialise(self) -> None:
        self._until = self.p.clock() + self.p.cell.dialogue.confirm_timeout_s

    def update(self) -> Status:
        u = self.bb.get("/inputs/utterance")
        if u is not None and u.answer == "yes":
            return Status.SUCCESS
        if u is not None and u.answer == "no":
            return self.fail(self.p.cell.phrase("failed", reason="the selection was not confirmed"))
        if self.p.clock() >= self._until:
            return self.fail(self.p.cell.phrase("failed", reason="no answer"))
        self.feedback_message = "waiting for yes or no"
        return Status.RUNNING


class RobotSkill(CellBehaviour):
    """Runs one robot skill: starts it on ``initialise``, polls it in ``update``, stops the
    robot in ``terminate`` when interrupted.

    pick: ``/task/object``; place: a free spot of the area ``/task/place`` (or the default
    spot with ``default``);
    give: the held object, else ``/task/object`` (fetched first).
    SUCCESS/FAILURE: the skill's outcome (the reason goes to ``/task/failure``); RUNNING: moving.
    """

    reads = ("/task/object", "/task/place", "/inputs/robot", "/inputs/detections")
    writes = ("/task/failure",)

    def __init__(self, skill: str, *, default: bool = False) -> None:
        self.skill = skill
        self.default = default
        super().__init__(f"Robot {skill}" + (" (default spot)" if default else ""))

    def initialise(self) -> None:
        p, robot = self.p, self.p.robot
        obj: SnapResult | None = self.bb.get("/task/object")
        if self.skill == "pick":
            assert obj is not None
            robot.pick(obj.target_id, obj.p_base)
        elif self.skill == "place":
            if self.default:
                x, y = p.cell.dialogue.default_place
                xyz = p.cell.robot.base_from_workplane.apply([x, y, 0.0]).tolist()
                robot.place((xyz[0], xyz[1], xyz[2]), None)
            else:
                place: SnapResult = self.bb.get("/task/place")
                area = (p.areas if p.areas is not None else p.cell.areas).get(place.target_id)
                p_base = place.p_base
                if area is not None:  # a free spot of the area, not its centre (a pile)
                    to_wp = p.cell.robot.base_from_workplane.inverse()
                    occupied = [tuple(to_wp.apply(d.p_base)[:2]) for d in self.bb.get("/inputs/detections")]
                    x, y = free_spot(area, occupied)
                    xyz = p.cell.robot.base_from_workplane.apply([x, y, 0.0]).tolist()
                    p_base = (xyz[0], xyz[1], xyz[2])
                robot.place(p_base, place.target_id)
        else:
            state = self.bb.get("/inputs/robot")
            if state is not None and state.holding is not None:
                robot.give(None, None)
            else:
                assert obj is not None
                robot.give(obj.target_id, obj.p_base)

    def update(self) -> Status:
        robot = self.p.robot
        status = robot.poll()
        if status is SkillStatus.SUCCEEDED:
            self.p.events.record("skill", skill=self.skill, ok=True, holding=robot.state.holding)
            return Status.SUCCESS
        if status is SkillStatus.FAILED:
            reason = robot.failure.value if robot.failure else "unknown"
            self.p.events.record("skill", skill=self.skill, ok=False, reason=reason)
            return self.fail(self.p.cell.phrase("failed", reason=reason))
        self.feedback_message = f"{self.skill} running"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self.ports is not None and self.p.robot.state.busy:
            self.p.robot.stop()


# -- phrase fields -----------------------------------------------------------------------------
def spoken_class(p: CellPorts, class_id: str | None) -> str:
    c = p.cell.classes.get(class_id or "")
    return c.names[0] if c else (class_id or "object")


def object_name(b: CellBehaviour) -> dict[str, str]:
    obj: SnapResult | None = b.bb.get("/task/object")
    return {"object": spoken_class(b.p, obj.class_id if obj else None)}


def held_class(b: CellBehaviour) -> str | None:
    """The class of the object in the gripper (from the world's objects or the selection)."""
    state = b.bb.get("/inputs/robot")
    held = state.holding if state else None
    if held is None:
        return None
    objects = {o.id: o.class_id for o in b.p.cell.objects}
    obj: SnapResult | None = b.bb.get("/task/object")
    return objects.get(held) or (obj.class_id if obj and obj.target_id == held else None)


def held_name(b: CellBehaviour) -> dict[str, str]:
    class_id = held_class(b) or b.bb.get("/task/carried")
    return {"object": spoken_class(b.p, class_id) if class_id else "object"}


def given_name(b: CellBehaviour) -> dict[str, str]:
    """What was handed over: the carried object's class, else the selected object's."""
    carried = b.bb.get("/task/carried")
    return {"object": spoken_class(b.p, carried)} if carried else object_name(b)


def area_name(b: CellBehaviour) -> dict[str, str]:
    place: SnapResult | None = b.bb.get("/task/place")
    area = b.p.cell.areas.get(place.target_id) if place else None
    name = area.names[0] if area else (place.target_id.replace("_", " ") if place else "area")
    return {"area": name, **held_name(b)}


def seen_objects(b: CellBehaviour) -> dict[str, str]:
    classes = sorted({d.class_id for d in b.bb.get("/inputs/detections")})
    names = [spoken_class(b.p, c) for c in classes]
    text = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1] if names else "nothing"
    return {"objects": text}
