"""Data gathering at the front of the tree, and the conditions that read what it gathered.

Decisions read only the blackboard; :class:`GatherInputs` is the one behaviour that reads the
input ports.
"""

from __future__ import annotations

from py_trees.common import Status

from modalities.cell import classes_of
from trees.base import CellBehaviour
from trees.keys import (
    INPUTS_DETECTIONS,
    INPUTS_GESTURES,
    INPUTS_OBSTACLES,
    INPUTS_OPERATOR,
    INPUTS_ROBOT,
    INPUTS_UNSEEN_BECAUSE,
    INPUTS_UTTERANCE,
    TASK_FAILURE,
    TASK_GROUP,
)


class GatherInputs(CellBehaviour):
    """Copies the ports' latest values to the blackboard: the next utterance (consumed once),
    the filtered detections, the operator's fresh gesture points and the robot's state.
    Always SUCCESS.

    Blackboard: writes ``/inputs/utterance``, ``/inputs/detections``,
    ``/inputs/obstacles`` (everything detected, unfiltered: where nothing is put down),
    ``/inputs/unseen_because`` (why no detection is kept when objects were detected),
    ``/inputs/robot``, ``/inputs/gestures``, ``/inputs/operator``.
    """

    writes = (INPUTS_UTTERANCE, INPUTS_DETECTIONS, INPUTS_OBSTACLES, INPUTS_UNSEEN_BECAUSE,
              INPUTS_ROBOT, INPUTS_GESTURES, INPUTS_OPERATOR)  # fmt: skip

    def update(self) -> Status:
        p = self.p
        heard = p.inputs.utterances.pop()
        self.write(INPUTS_UTTERANCE, None if heard is None else heard[1])
        now = p.clock()
        detections = p.inputs.detections(now)
        self.write(INPUTS_DETECTIONS, detections)
        self.write(INPUTS_OBSTACLES, p.inputs.obstacles(now))
        self.write(INPUTS_UNSEEN_BECAUSE, None if detections else p.inputs.why_none(now))
        stale = p.cell.gesture.stale_after_s
        fresh = {(g.person_id, g.arm): g for g in p.inputs.latest_gestures(since=now - stale)}
        self.write(INPUTS_GESTURES, fresh)
        self.write(INPUTS_OPERATOR, p.inputs.operator)
        p.robot.poll()
        self.write(INPUTS_ROBOT, p.robot.state)
        return self.done(f"heard: {heard[1].text!r}" if heard else "nothing heard")


class IsHolding(CellBehaviour):
    """SUCCESS when the robot holds an object, else FAILURE.

    Blackboard: reads ``/inputs/robot``.
    """

    reads = (INPUTS_ROBOT,)

    def update(self) -> Status:
        state = self.read(INPUTS_ROBOT)
        if state is not None and state.holding is not None:
            return self.done(f"holding {state.holding}")
        return self.no("holding nothing")


class ObjectsSeen(CellBehaviour):
    """SUCCESS when something (of the task's group, if any) is detected; FAILURE with
    "No object seen." otherwise, or, when objects were detected and none is kept, with why
    ("No object seen: bb1 (big bolt) was seen 2.8 s ago, more than detection.max_age ...").

    Blackboard: reads ``/inputs/detections``, ``/inputs/unseen_because``, ``/task/group``;
    writes ``/task/failure``.
    """

    reads = (INPUTS_DETECTIONS, INPUTS_UNSEEN_BECAUSE, TASK_GROUP)
    writes = (TASK_FAILURE,)

    def update(self) -> Status:
        detections = self.read(INPUTS_DETECTIONS)
        group = self.read(TASK_GROUP)
        if group is not None:
            wanted = classes_of(self.p.cell.classes, group)
            detections = [d for d in detections if d.class_id in wanted]
        if detections:
            return self.done(f"{len(detections)} seen")
        because = self.read(INPUTS_UNSEEN_BECAUSE)
        if because is not None and group is None:
            self.p.events.record("notice", text=f"no object kept: {because}")
            return self.fail(self.p.cell.phrase("no_object_seen_because", reason=because))
        return self.fail(self.p.cell.phrase("no_object_seen"))
