"""The decision layer: ``create_root(cell)`` builds the whole tree from stock py_trees
composites and the cell's behaviours; each factory below returns one named subtree.

Shape (a tick runs top to bottom)::

    Cell (sequence)
    ├── Gather (sequence): inputs -> blackboard; a heard command becomes the task
    └── Priorities (selector, reactive)
        ├── Stop guard: "stop" heard -> robot stop, snaps cancelled, speech cleared, said
        ├── Task flows (sequence): a task under way? (idle, no flow is ticked)
        │   └── Which task (selector): the Pick / Place / Give / Repeat flows, each guarded
        │       by the task's command; a motion heard unsure is asked back first ("Pick the
        │       big bolt?"); a failing step is said ("Sorry, that failed: ...") and the task ends
        └── Idle

``__init__`` of every behaviour is pure: the tree renders with no robot and no ROS;
``setup(ports=CellPorts(...), snap_servers=...)`` connects it to a cell (see
``app.runtime.decision.build_decision_layer``).
"""

from __future__ import annotations

import operator

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import ComparisonExpression
from py_trees.composites import Selector, Sequence

from skills.clock import Clock
from skills.snap.goal import TargetType
from trees.dialogue import (
    AskBack,
    HeardSure,
    Prompt,
    RefuseUnsure,
    RemindToPoint,
    RepeatLast,
    Say,
    SayFailure,
    WaitForAnswer,
    area_name,
    given_name,
    held_name,
    object_name,  # fmt: skip
)
from trees.doubt import MAX_QUESTIONS, AskWhich, IsSure, ListenForChoice, RefuseDoubt, SaidWhich
from trees.inputs import GatherInputs, IsHolding, ObjectsSeen
from trees.keys import TASK_GIVE_HELD
from trees.ports import TreeCell
from trees.robot_skills import RobotSkill
from trees.selection import (
    CheckGraspable,
    ChooseSpot,
    DecideWhatToGive,
    NoNewerCommand,
    NoteCarried,
    PrepareSelection,
    TakeSelection,  # fmt: skip
)
from trees.snap import create_snap_selection
from trees.task import AcceptCommand, CommandIs, EndTask, StopEverything, StopRequested, TaskUnderWay


def create_root(cell: TreeCell, clock: Clock | None = None) -> Behaviour:
    """The decision layer for ``cell``; ``clock`` serves the snap policy's time window."""
    priorities = Selector(
        "Priorities",
        memory=False,
        children=[
            stop_guard(),
            task_flows(
                flow("pick", heard_right(cell, "pick", pick(cell, clock))),
                flow("place", heard_right(cell, "place", place(cell, clock))),
                flow("give", heard_right(cell, "give", give(cell, clock))),
                flow("repeat", RepeatLast("Repeat last")),
            ),
            py_trees.behaviours.Success("Idle"),
        ],
    )
    return Sequence("Cell", memory=False, children=[gather(), priorities])


def flows(root: Behaviour) -> list[Behaviour]:
    """The flows of a tree :func:`create_root` built, in their order of priority: the stop
    guard, then each task's (what the tree's pictures draw one by one)."""
    priorities = root.children[1]
    task = next(c for c in priorities.children if c.name == "Task flows")
    return [priorities.children[0], *task.children[1].children]


def task_flows(*each: Behaviour) -> Behaviour:
    """The flows of the tasks, ticked once there is a task: idle (half the ticks of a
    session), one condition fails where each flow's guard would in turn (a third of an idle
    tick: py_trees restarts every sequence it ticks again, stopping its children twice)."""
    which = Selector("Which task", memory=False, children=list(each))
    return Sequence("Task flows", memory=False, children=[TaskUnderWay("Task?"), which])


def gather() -> Behaviour:
    """Inputs to the blackboard, then the command queue."""
    return Sequence("Gather", memory=False, children=[GatherInputs("Inputs"), AcceptCommand("Accept command")])


def stop_guard() -> Behaviour:
    """ "stop" heard this tick: everything stops, within the tick."""
    return Sequence("Stop guard", memory=False, children=[StopRequested("Stop heard?"), StopEverything("Stop")])


def flow(command: str, body: Behaviour) -> Behaviour:
    """``body`` while the task is ``command``; if it fails, say why and end the task."""
    done = Sequence(command.capitalize(), memory=True, children=[body, EndTask(f"{command} done")])
    explain = Sequence(f"{command} failed", memory=True, children=[SayFailure("Say why"), EndTask(ok=False)])
    return Sequence(
        f"{command.capitalize()} flow",
        memory=False,
        children=[CommandIs(command), Selector(f"{command} or explain", memory=True, children=[done, explain])],
    )


def heard_right(cell: TreeCell, command: str, body: Behaviour) -> Behaviour:
    """``body`` once the command is known to be heard right: sure, or asked back ("Pick the
    big bolt?") and answered yes; with ``dialogue.confirm: never`` an unsure command is
    refused with what was heard. Nothing moves before."""
    if cell.dialogue.confirm == "never":
        unsure: Behaviour = RefuseUnsure("Refuse unsure")
    else:
        unsure = Sequence("Ask back", memory=True,
                          children=[AskBack("Ask back"), WaitForAnswer("Yes or no?", asked="the command")])  # fmt: skip
    check = Selector("Heard right?", memory=True, children=[HeardSure("Heard sure?"), unsure])
    return Sequence(f"{command.capitalize()} as heard", memory=True, children=[check, body])


def selection(
    cell: TreeCell, clock: Clock | None, target: TargetType, into: str, outside_areas: bool = False
) -> Behaviour:
    """Ask the snap servers for ``target`` in parallel (reminding the operator to point when
    they stop), keep the answer in ``/task/<into>``, make sure of it (:func:`make_sure`),
    then, with ``dialogue.confirm: always``, ask for a yes; all of it ends, failing, when
    another command is heard meanwhile."""
    snap = cell.snap
    race = create_snap_selection(
        f"Race for {target.value}", snap.servers[target.value], policy=snap.policy, window_s=snap.window_s, clock=clock
    )
    # the race's failure must reach TakeSelection, which says why: a selector lets it through
    race_or_not = Selector(f"{target.value} answer", memory=True, children=[race, py_trees.behaviours.Success("none")])
    waiting = py_trees.composites.Parallel(
        f"Wait for the {target.value}",
        policy=py_trees.common.ParallelPolicy.SuccessOnSelected(children=[race_or_not]),
        children=[race_or_not, RemindToPoint(target)],
    )
    steps: list[Behaviour] = [
        PrepareSelection(target, outside_areas),
        waiting,
        TakeSelection(into),
        make_sure(cell, clock, target, into),
    ]
    if cell.dialogue.confirm == "always":
        steps += [Say("confirm"), WaitForAnswer("Yes or no?")]
    select = Sequence(f"Select {target.value}", memory=True, children=steps)
    # a command heard meanwhile ends the selection: the gestures that follow are for that one
    return py_trees.composites.Parallel(
        f"Select {target.value} until another command",
        policy=py_trees.common.ParallelPolicy.SuccessOnSelected(children=[select]),
        children=[select, NoNewerCommand(target)],
    )


def make_sure(cell: TreeCell, clock: Clock | None, target: TargetType, into: str) -> Behaviour:
    """A sure selection goes on; an unsure one the command already settled ("pick the left
    big bolt") takes the one it named; else it is asked about ("The left or the right big
    bolt?") and answered by speech or by a gesture sure among the two, asked at most
    ``MAX_QUESTIONS`` times; with ``dialogue.confirm: never`` it is refused. Nothing moves on
    doubt."""
    if cell.dialogue.confirm == "never":
        doubt: Behaviour = RefuseDoubt(into)
    else:
        gestures = [s for s in cell.snap.servers[target.value] if s.startswith("gesture_")]
        answers: list[Behaviour] = [ListenForChoice(into)]
        if gestures:
            again = create_snap_selection(f"Point again at the {target.value}", gestures, policy="first_valid",
                                          window_s=0.0, clock=clock)  # fmt: skip
            answers.append(Sequence(f"Pointed {into}", memory=True, children=[again, TakeSelection(into)]))
        answered = py_trees.composites.Parallel(
            f"Answer which {into}", policy=py_trees.common.ParallelPolicy.SuccessOnOne(), children=answers
        )
        ask = Sequence(f"Question about the {into}", memory=True, children=[AskWhich(into), answered])
        doubt = py_trees.decorators.Retry(f"Ask at most {MAX_QUESTIONS} times", ask, num_failures=MAX_QUESTIONS)
    return Selector(f"Sure of the {into}", memory=True, children=[IsSure(into), SaidWhich(into), doubt])


def choose_object(cell: TreeCell, clock: Clock | None, for_place: bool = False) -> Behaviour:
    """Something seen, a prompt, the selection, and only a class the robot may grasp; for a
    place (picking first), nothing that already lies in a place area."""
    return Sequence(
        "Choose object",
        memory=True,
        children=[
            ObjectsSeen("Objects seen?"),
            Prompt(TargetType.OBJECT),
            selection(cell, clock, TargetType.OBJECT, "object", outside_areas=for_place),
            CheckGraspable("Graspable?"),
            Say("snapped_object", object_name),
        ],
    )


def hands_free() -> Behaviour:
    """Nothing held, or the held object put down at the default spot first (and said)."""
    put_down = Sequence(
        "Put down first",
        memory=True,
        children=[Say("holding_already", held_name), ChooseSpot(default=True), RobotSkill("place", "Robot put down")],
    )
    return Selector(
        "Hands free",
        memory=True,
        children=[py_trees.decorators.Inverter("Not holding?", IsHolding("Holding?")), put_down],
    )


def pick(cell: TreeCell, clock: Clock | None, name: str = "Pick object", for_place: bool = False) -> Behaviour:
    """Hands free, choose the object (for a place: not one lying in an area), pick it."""
    return Sequence(
        name,
        memory=True,
        children=[
            hands_free(),
            choose_object(cell, clock, for_place),
            Say("picking", object_name, announce=True),
            RobotSkill("pick"),
            Say("picked", held_name),  # what the robot reports holding, not what was meant
        ],
    )


def place(cell: TreeCell, clock: Clock | None) -> Behaviour:
    """Pick first when nothing is held (and say so), select the area, place on a free spot."""
    holding = Selector(
        "Holding something",
        memory=True,
        children=[
            IsHolding("Holding?"),
            Sequence(
                "Pick first",
                memory=True,
                children=[Say("nothing_held"), pick(cell, clock, "Pick it first", for_place=True)],
            ),
        ],
    )
    return Sequence(
        "Place object",
        memory=True,
        children=[
            holding,
            NoteCarried("Note carried"),
            Prompt(TargetType.AREA),
            selection(cell, clock, TargetType.AREA, "place"),
            Say("snapped_area", area_name),
            ChooseSpot(),
            Say("placing", area_name, announce=True),
            RobotSkill("place"),
            Say("placed", area_name),
        ],
    )


def give(cell: TreeCell, clock: Clock | None) -> Behaviour:
    """Hand over the held object, or choose one and hand it over (fetching it is part of the
    skill; what is held and not asked for is put down first). Which of the two is decided
    once, when the give starts: a failure in one does not fall through to the other."""

    def when(give_held: bool) -> Behaviour:
        check = ComparisonExpression(variable=TASK_GIVE_HELD, value=give_held, operator=operator.eq)
        return py_trees.behaviours.CheckBlackboardVariableValue("Held?" if give_held else "Not held?", check=check)

    held = Sequence(
        "Give held",
        memory=True,
        children=[when(True), NoteCarried("Note carried"), Say("giving", held_name, announce=True), RobotSkill("give")],
    )
    chosen = Sequence(
        "Give chosen",
        memory=True,
        children=[
            when(False),
            hands_free(),
            choose_object(cell, clock),
            Say("giving", object_name, announce=True),
            RobotSkill("give"),
        ],
    )
    return Sequence(
        "Give object",
        memory=True,
        children=[
            DecideWhatToGive("Held or chosen"),
            Selector("What to give", memory=True, children=[held, chosen]),
            Say("given", given_name),
        ],
    )
