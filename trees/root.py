"""The decision layer: ``create_root(cell)`` builds the whole tree.

Shape (a tick runs top to bottom)::

    Cell (sequence)
    ├── Gather (sequence): inputs -> blackboard; a heard command becomes the task
    └── Priorities (selector, reactive)
        ├── Stop guard: "stop" heard -> robot stop, snaps cancelled, speech cleared, said
        ├── Pick / Place / Give / Repeat flows, each guarded by the task's command;
        │   a failing step is said ("Sorry, that failed: ...") and the task ends
        └── Idle

``__init__`` of every behaviour is pure: the tree renders with no robot and no ROS;
``setup(ports=CellPorts(...), snap_servers=...)`` connects it to a cell.
"""

from __future__ import annotations

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.composites import Selector, Sequence

from modalities.cell import CellConfig
from skills.clock import Clock
from skills.snap.goal import TargetType
from trees.behaviours import (
    AcceptCommand,
    CommandIs,
    EndTask,
    GatherInputs,
    IsHolding,
    NoteCarried,
    ObjectsSeen,
    PrepareSelection,
    Prompt,
    RepeatLast,
    RobotSkill,
    Say,
    SayFailure,
    StopEverything,
    StopRequested,
    TakeSelection,
    WaitForAnswer,
    area_name,
    given_name,
    held_name,
    object_name,
)
from trees.idioms import IfThenElse
from trees.snap import create_snap_selection


def create_root(cell: CellConfig, clock: Clock | None = None) -> Behaviour:
    """The decision layer for ``cell``; ``clock`` serves the snap policy's time window."""
    gather = Sequence("Gather", memory=False, children=[GatherInputs("Inputs"), AcceptCommand("Accept command")])
    stop_guard = Sequence("Stop guard", memory=False, children=[StopRequested("Stop heard?"), StopEverything("Stop")])
    priorities = Selector(
        "Priorities",
        memory=False,
        children=[
            stop_guard,
            flow("pick", pick_steps(cell, clock)),
            flow("place", place_steps(cell, clock)),
            flow("give", give_steps(cell, clock)),
            flow("repeat", [RepeatLast("Repeat last")]),
            py_trees.behaviours.Success("Idle"),
        ],
    )
    return Sequence("Cell", memory=False, children=[gather, priorities])


def flow(command: str, steps: list[Behaviour]) -> Behaviour:
    """``steps`` while the task is ``command``; if one fails, say why and end the task."""
    body = Sequence(command.capitalize(), memory=True, children=[*steps, EndTask(f"{command} done")])
    explain = Sequence(f"{command} failed", memory=True, children=[SayFailure("Say why"), EndTask(ok=False)])
    return Sequence(
        f"{command.capitalize()} flow",
        memory=False,
        children=[CommandIs(command), Selector(f"{command} or explain", memory=True, children=[body, explain])],
    )


def select(cell: CellConfig, clock: Clock | None, target: TargetType, into: str) -> list[Behaviour]:
    """Ask the snap servers for ``target`` in parallel and keep the answer in ``/task/<into>``."""
    snap = cell.snap
    race = create_snap_selection(
        f"Select {target.value}", snap.servers[target.value], policy=snap.policy, window_s=snap.window_s, clock=clock
    )
    # the race's failure must reach TakeSelection, which says why: a selector lets it through
    race_or_not = Selector(f"{target.value} answer", memory=True, children=[race, py_trees.behaviours.Success("none")])
    steps: list[Behaviour] = [PrepareSelection(target), race_or_not, TakeSelection(into)]
    if cell.dialogue.confirm:
        steps += [Say("confirm"), WaitForAnswer("Yes or no?")]
    return steps


def select_object(cell: CellConfig, clock: Clock | None) -> list[Behaviour]:
    return [
        ObjectsSeen("Objects seen?"),
        Prompt(TargetType.OBJECT),
        *select(cell, clock, TargetType.OBJECT, "object"),
        Say("snapped_object", object_name),
    ]


def pick_steps(cell: CellConfig, clock: Clock | None) -> list[Behaviour]:
    """Hands free (placing a held object at the default spot first), select, pick."""
    free = Selector(
        "Hands free",
        memory=True,
        children=[
            py_trees.decorators.Inverter("Not holding?", IsHolding("Holding?")),
            Sequence(
                "Put down first",
                memory=True,
                children=[Say("holding_already", held_name), RobotSkill("place", default=True)],
            ),
        ],
    )
    return [
        free,
        *select_object(cell, clock),
        Say("picking", object_name),
        RobotSkill("pick"),
        Say("picked", object_name),
    ]


def place_steps(cell: CellConfig, clock: Clock | None) -> list[Behaviour]:
    """Pick first when nothing is held (and say so), select the area, place."""
    holding = Selector(
        "Holding something",
        memory=True,
        children=[
            IsHolding("Holding?"),
            Sequence("Pick first", memory=True, children=[Say("nothing_held"), *pick_steps(cell, clock)]),
        ],
    )
    return [
        holding,
        NoteCarried("Note carried"),
        Prompt(TargetType.AREA),
        *select(cell, clock, TargetType.AREA, "place"),
        Say("snapped_area", area_name),
        Say("placing", area_name),
        RobotSkill("place"),
        Say("placed", area_name),
    ]


def give_steps(cell: CellConfig, clock: Clock | None) -> list[Behaviour]:
    """Hand over the held object, or select one and hand it over (fetching it is part of the
    skill)."""
    held = Sequence(
        "Give held", memory=True, children=[NoteCarried("Note carried"), Say("giving", held_name), RobotSkill("give")]
    )
    chosen = Sequence(
        "Give chosen",
        memory=True,
        children=[*select_object(cell, clock), Say("giving", object_name), RobotSkill("give")],
    )
    return [IfThenElse("What to give", IsHolding("Holding?"), held, chosen), Say("given", given_name)]
