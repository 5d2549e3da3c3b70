"""The selection's hand-over and its guard on small trees, tick by tick, as py_trees tests its
own: the blackboard written by the test, every node's status asserted after each tick."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status

from skills.snap.goal import SnapResult, TargetType
from trees.keys import (
    SNAP_FAILURE,
    SNAP_GROUP,
    SNAP_RESULT,
    SNAP_SERVER,
    SNAP_TARGET,
    TASK_AREA,
    TASK_COMMAND,
    TASK_FAILURE,
    TASK_GROUP,
    TASK_NEXT,
    TASK_OBJECT,
    TASK_SELECTING,
)
from trees.selection import CheckGraspable, NoNewerCommand, PrepareSelection, TakeSelection

from .conftest import small_tree_ports


@pytest.fixture
def rig(cell):
    """The cell's ports (a simulated robot, a console voice) and a blackboard writer."""
    keys = (SNAP_RESULT, SNAP_SERVER, SNAP_FAILURE, TASK_GROUP, TASK_AREA, TASK_NEXT, TASK_COMMAND, TASK_OBJECT,
            TASK_FAILURE, TASK_SELECTING, SNAP_TARGET, SNAP_GROUP)  # fmt: skip
    return small_tree_ports(cell, *keys)


def setup(root, ports):
    for node in root.iterate():
        node.setup(ports=ports)
    return root


def an_object(class_id: str, instance: str) -> SnapResult:
    return SnapResult(instance, TargetType.OBJECT, class_id, (0.3, 0.3, 0.0), False, 1.0, "speech")


def test_the_selection_is_taken_checked_and_kept_for_the_task(rig, cell):
    ports, writer = rig
    prepare, take = PrepareSelection(TargetType.OBJECT), TakeSelection("object")
    check = CheckGraspable("Graspable?")
    root = setup(py_trees.composites.Sequence("select", memory=False, children=[prepare, take, check]), ports)

    writer.set(TASK_GROUP, "bolt")
    root.tick_once()  # the snap has not answered: nothing is taken
    assert (root.status, prepare.status, take.status, check.status) == (
        Status.FAILURE, Status.SUCCESS, Status.FAILURE, Status.INVALID)  # fmt: skip
    assert writer.get(SNAP_TARGET) is TargetType.OBJECT and writer.get(SNAP_GROUP) == "bolt"
    assert writer.get(TASK_FAILURE) == cell.phrase("failed", reason="no selection")
    assert writer.get(TASK_OBJECT) is None

    writer.set(SNAP_RESULT, an_object("bolt_hole", "bh1"))
    writer.set(SNAP_SERVER, "speech_object")
    root.tick_once()  # a bolt hole: taken, then refused before it can reach the robot
    assert (root.status, prepare.status, take.status, check.status) == (
        Status.FAILURE, Status.SUCCESS, Status.SUCCESS, Status.FAILURE)  # fmt: skip
    assert writer.get(TASK_FAILURE) == cell.phrase("cannot_grasp", object="bolt hole")
    assert take.feedback_message == "bh1 from speech_object"

    writer.set(SNAP_RESULT, an_object("big_bolt", "bb1"))
    root.tick_once()
    assert (root.status, prepare.status, take.status, check.status) == (
        Status.SUCCESS, Status.SUCCESS, Status.SUCCESS, Status.SUCCESS)  # fmt: skip
    assert writer.get(TASK_OBJECT).target_id == "bb1"
    assert check.feedback_message == "big_bolt: grasp 2.2 cm, 30 N"
    assert [e.fields["target"] for e in ports.events.of("snap")] == ["bh1", "bb1"]


def test_a_newer_command_ends_a_waiting_selection_and_an_announced_one_does_not(rig, cell):
    from modalities.speech import UtteranceParser

    ports, writer = rig
    parse = UtteranceParser(cell).parse
    guard = NoNewerCommand(TargetType.OBJECT)
    waiting = py_trees.behaviours.Running("waiting for a gesture")
    root = setup(py_trees.composites.Parallel("select", py_trees.common.ParallelPolicy.SuccessOnOne(),
                                              children=[guard, waiting]), ports)  # fmt: skip
    writer.set(TASK_COMMAND, "pick")
    announced = parse("give me the screwdriver")
    writer.set(TASK_NEXT, announced)  # already waiting when the selection began: it comes after
    root.tick_once()
    assert (root.status, guard.status, waiting.status) == (Status.RUNNING, Status.RUNNING, Status.RUNNING)
    assert guard.feedback_message == "the waiting one comes after"
    assert writer.get(TASK_SELECTING) == "object"

    root.tick_once()
    assert (root.status, guard.status, waiting.status) == (Status.RUNNING, Status.RUNNING, Status.RUNNING)

    writer.set(TASK_NEXT, parse("place it in the left area"))  # heard while the pick waits
    root.tick_once()
    assert (root.status, guard.status, waiting.status) == (Status.FAILURE, Status.FAILURE, Status.INVALID)
    assert writer.get(TASK_FAILURE) == cell.phrase("replaced", command="place", current="pick")
    assert writer.get(TASK_SELECTING) is None  # terminate() said the selection is over
