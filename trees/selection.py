"""Around the parallel selection (:mod:`trees.snap`): what is asked for, what was chosen,
whether the robot may take it, and where a held object goes down."""

from __future__ import annotations

from py_trees.common import Status

from modalities.cell import PlaceArea, classes_of
from skills.placement import free_spot
from skills.snap.goal import SnapResult, TargetType
from trees.base import CellBehaviour
from trees.dialogue import held_class, spoken_class
from trees.keys import (
    INPUTS_OBSTACLES,
    INPUTS_ROBOT,
    SNAP_AMONG,
    SNAP_AREA,
    SNAP_FAILURE,
    SNAP_GROUP,
    SNAP_OUTSIDE_AREAS,
    SNAP_RESULT,
    SNAP_SERVER,
    SNAP_TARGET,
    TASK_AREA,
    TASK_CARRIED,
    TASK_COMMAND,
    TASK_FAILURE,
    TASK_GIVE_HELD,
    TASK_GROUP,
    TASK_NEXT,
    TASK_OBJECT,
    TASK_PLACE,
    TASK_SELECTED,
    TASK_SELECTING,
    TASK_SPOT,
)

DEFAULT_SPOT_M = 0.20  # the side of the square around dialogue.default_place where put-downs go


class PrepareSelection(CellBehaviour):
    """Writes the snap request (target type, the task's group and area) to ``/snap/*``.
    Always SUCCESS. The one copy from ``/task/`` to ``/snap/``, and why there is one: the
    snap composite reads only this selection's request, which the selection itself narrows
    (a class named to a question, ``/snap/group``; the candidates asked about,
    ``/snap/among``) without changing what the task was asked for.

    Blackboard: reads ``/task/group``, ``/task/area``; writes ``/snap/target``,
    ``/snap/group``, ``/snap/area``, ``/snap/among`` (None: every candidate),
    ``/snap/outside_areas``.

    Args:
        outside_areas: objects lying in a place area are no candidates (a pick first, for
            a place).
    """

    reads = (TASK_GROUP, TASK_AREA)
    writes = (SNAP_TARGET, SNAP_GROUP, SNAP_AREA, SNAP_AMONG, SNAP_OUTSIDE_AREAS)

    def __init__(self, target: TargetType, outside_areas: bool = False) -> None:
        self.target = target
        self.outside_areas = outside_areas
        super().__init__(f"Ask for {target.value}" + (" outside the areas" if outside_areas else ""))

    def update(self) -> Status:
        group = self.read(TASK_GROUP) if self.target is TargetType.OBJECT else None
        area = self.read(TASK_AREA) if self.target is TargetType.AREA else None
        self.write(SNAP_TARGET, self.target)
        self.write(SNAP_GROUP, group)
        self.write(SNAP_AREA, area)
        self.write(SNAP_AMONG, None)
        self.write(SNAP_OUTSIDE_AREAS, self.outside_areas)
        return self.done(f"{self.target.value}" + (f" of {group}" if group else "") + (f" in {area}" if area else ""))


class NoNewerCommand(CellBehaviour):
    """RUNNING while no command heard since the selection began waits; FAILURE, saying so
    ("I will place instead of the pick."), once one does: a selection still waiting when the
    operator has moved on to the next command ("place" while the pick still waits for a
    gesture) would take the gesture meant for that one. Run beside a selection, it ends it
    (and the task) so that the waiting command starts. A command already waiting when the
    selection began was announced to come after this task, and leaves it be. While it runs,
    ``/task/selecting`` says so (:class:`~trees.task.AcceptCommand` then leaves the one
    announcement to this behaviour).

    Blackboard: reads ``/task/next``, ``/task/command``; writes ``/task/failure``,
    ``/task/selecting``.
    """

    reads = (TASK_NEXT, TASK_COMMAND)
    writes = (TASK_FAILURE, TASK_SELECTING)

    def __init__(self, target: TargetType) -> None:
        self.target = target
        super().__init__(f"No command after the {target.value}?")
        self._announced: object = None

    def initialise(self) -> None:
        self._announced = self.read(TASK_NEXT)
        self.write(TASK_SELECTING, self.target.value)

    def update(self) -> Status:
        waiting = self.read(TASK_NEXT)
        if waiting is None or waiting is self._announced:
            self.feedback_message = "no other command waits" if waiting is None else "the waiting one comes after"
            return Status.RUNNING
        current = self.read(TASK_COMMAND) or "task"
        return self.fail(self.p.cell.phrase("replaced", command=waiting.command, current=current))

    def terminate(self, new_status: Status) -> None:
        self.write(TASK_SELECTING, None)


class TakeSelection(CellBehaviour):
    """Moves the snap answer to ``/task/object`` or ``/task/place`` (an unsure one too: it
    holds the candidates a question asks about); FAILURE (with the reasons) when the
    selection failed. The one copy from ``/snap/`` to ``/task/``, and why there is one:
    ``/snap/*`` is one selection's, reset when the next begins (a place's selection follows
    a pick's), while the task keeps what each selection chose until it ends.

    Blackboard: reads ``/snap/result``, ``/snap/server``, ``/snap/failure``; writes
    ``/task/object`` or ``/task/place``, ``/task/failure``.
    """

    reads = (SNAP_RESULT, SNAP_SERVER, SNAP_FAILURE)
    writes = (TASK_OBJECT, TASK_PLACE, TASK_FAILURE)

    def __init__(self, into: str) -> None:
        self.into = into
        super().__init__(f"Take {into}")

    def update(self) -> Status:
        result: SnapResult | None = self.read(SNAP_RESULT)
        if result is None:
            reason = self.read(SNAP_FAILURE) or "no selection"
            return self.fail(self.p.cell.phrase("failed", reason=reason))
        self.write(TASK_SELECTED[self.into], result)
        server = self.read(SNAP_SERVER)
        self.p.events.record(
            "snap", target=result.target_id, target_type=result.target.value, cls=result.class_id,
            server=server, confidence=round(result.confidence, 3), fallback=result.fallback, unsure=result.unsure,
            posterior={b.id: round(b.p, 3) for b in result.posterior}, reason=result.reason,
        )  # fmt: skip
        if result.unsure:
            return self.done(f"unsure, {result.reason}")
        return self.done(f"{result.target_id} from {server}")


class CheckGraspable(CellBehaviour):
    """FAILURE, saying why ("I cannot pick the bolt hole."), when the selected object's class
    is not graspable (or not a class of the cell): such a target never reaches the robot.

    Blackboard: reads ``/task/object``; writes ``/task/failure``.
    """

    reads = (TASK_OBJECT,)
    writes = (TASK_FAILURE,)

    def update(self) -> Status:
        obj: SnapResult | None = self.read(TASK_OBJECT)
        if obj is None:
            return self.fail(self.p.cell.phrase("failed", reason="nothing was selected"))
        c = self.p.cell.classes.get(obj.class_id or "")
        if c is None or not c.graspable:
            return self.fail(self.p.cell.phrase("cannot_grasp", object=spoken_class(self.p, obj.class_id)))
        return self.done(f"{c.id}: grasp {c.grasp_width_m * 100:.1f} cm, {c.grasp_force_n:.0f} N")


class NoteCarried(CellBehaviour):
    """Remembers the class of the held object in ``/task/carried`` (so that "Placed the big
    bolt" can be said after the gripper opened). Always SUCCESS.

    Blackboard: reads ``/inputs/robot``; writes ``/task/carried``.
    """

    reads = (INPUTS_ROBOT,)
    writes = (TASK_CARRIED,)

    def update(self) -> Status:
        carried = held_class(self)
        self.write(TASK_CARRIED, carried)
        return self.done(f"carrying {carried}")


class ChooseSpot(CellBehaviour):
    """Where the held object goes down: a free spot of the selected area ``/task/place`` (not
    its centre: a pile), or with ``default`` a free spot within ``DEFAULT_SPOT_M`` of the
    cell's ``dialogue.default_place``, away from every object detected (``/inputs/obstacles``:
    one the filter does not offer as a target, its class flickering, is still in the way).
    Writes ``(p_workplane, area_id)`` to ``/task/spot``. Always SUCCESS.

    Blackboard: reads ``/task/place``, ``/inputs/obstacles``; writes ``/task/spot``.
    """

    reads = (TASK_PLACE, INPUTS_OBSTACLES)
    writes = (TASK_SPOT,)

    def __init__(self, *, default: bool = False) -> None:
        self.default = default
        super().__init__("Default spot" if default else "Free spot")

    def update(self) -> Status:
        cell = self.p.cell
        occupied = [d.p_workplane[:2] for d in self.read(INPUTS_OBSTACLES)]
        if self.default:  # a free spot near the configured one: put-downs never pile up
            area_id = None
            spot = PlaceArea("default_place", ("default place",), cell.dialogue.default_place,
                             (DEFAULT_SPOT_M, DEFAULT_SPOT_M))  # fmt: skip
            x, y = free_spot(spot, occupied, reachable=cell.robot.reaches)
        else:
            place: SnapResult = self.read(TASK_PLACE)
            area_id = place.target_id
            area = cell.areas.get(area_id)
            if area is None:
                self.write(TASK_SPOT, (place.p_workplane, area_id))
                return self.done(f"{area_id}: its centre")
            x, y = free_spot(area, occupied, reachable=cell.robot.reaches)
        self.write(TASK_SPOT, ((x, y, 0.0), area_id))
        return self.done(f"({x:.2f}, {y:.2f}) on the board" + (f" in {area_id}" if area_id else ""))


class DecideWhatToGive(CellBehaviour):
    """Notes once, as a give starts, whether it hands over the held object
    (``/task/give_held``): something is held and the command named no class or group, or one
    the held object is of ("give me the bolt" while holding a screwdriver chooses a bolt, the
    screwdriver put down first). Always SUCCESS.

    Blackboard: reads ``/inputs/robot``, ``/task/group``; writes ``/task/give_held``.
    """

    reads = (INPUTS_ROBOT, TASK_GROUP)
    writes = (TASK_GIVE_HELD,)

    def update(self) -> Status:
        held = held_class(self)
        named = self.read(TASK_GROUP)
        matches = held is not None and (named is None or held in classes_of(self.p.cell.classes, named))
        self.write(TASK_GIVE_HELD, matches)
        if held is None:
            return self.done("one to choose")
        return self.done(f"the held {held}" if matches else f"a {named}, not the held {held}")
