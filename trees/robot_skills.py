"""Robot skills in the tree: start on ``initialise``, poll in ``update``, stop the robot in
``terminate`` when interrupted. The work happens behind the robot port."""

from __future__ import annotations

from py_trees.common import Status

from skills.robot import RobotFailure, SkillStatus
from skills.snap.goal import SnapResult
from trees.base import CellBehaviour
from trees.keys import INPUTS_ROBOT, TASK_FAILURE, TASK_OBJECT, TASK_SPOT


class RobotSkill(CellBehaviour):
    """Runs one robot skill.

    pick: the selected object ``/task/object`` (the whole selection: id, class, pose);
    place: at ``/task/spot`` (chosen by :class:`~trees.selection.ChooseSpot`);
    give: the held object, else ``/task/object`` (fetched first).
    SUCCESS/FAILURE: the skill's outcome (the reason goes to ``/task/failure``); RUNNING: moving.
    A pick (or a give that fetched) of an object selected by a gesture, finished without a
    stop, is a labelled gesture: the ports' ``learning`` is told where it fell and what it
    meant.

    Blackboard: reads ``/task/object``, ``/task/spot``, ``/inputs/robot``; writes
    ``/task/failure``.
    """

    reads = (TASK_OBJECT, TASK_SPOT, INPUTS_ROBOT)
    writes = (TASK_FAILURE,)

    def __init__(self, skill: str, name: str | None = None) -> None:
        self.skill = skill
        self._held_before = False
        super().__init__(name or f"Robot {skill}")

    def initialise(self) -> None:
        robot = self.p.robot
        obj: SnapResult | None = self.read(TASK_OBJECT)
        if self.skill == "pick":
            assert obj is not None, "pick without a selected object"
            robot.pick(obj)
        elif self.skill == "place":
            p_workplane, area_id = self.read(TASK_SPOT)
            robot.place(p_workplane, area_id)
        else:
            state = self.read(INPUTS_ROBOT)
            self._held_before = state is not None and state.holding is not None
            robot.give(None if self._held_before else obj)

    def update(self) -> Status:
        robot = self.p.robot
        status = robot.poll()
        if status is SkillStatus.SUCCEEDED:
            self.p.events.record("skill", skill=self.skill, ok=True, holding=robot.state.holding)
            self._learn()
            return self.done(f"{self.skill} done")
        if status is SkillStatus.FAILED:
            reason = robot.failure.value if robot.failure else "unknown"
            self.p.events.record("skill", skill=self.skill, ok=False, reason=reason)
            obj: SnapResult | None = self.read(TASK_OBJECT)
            cls = self.p.cell.classes.get(obj.class_id or "") if obj is not None else None
            if robot.failure is RobotFailure.UNREACHABLE and self.skill != "place" and cls is not None:
                return self.fail(self.p.cell.phrase("out_of_reach", object=cls.names[0]))  # said why, by name
            return self.fail(self.p.cell.phrase("failed", reason=reason))
        self.feedback_message = f"{self.skill} running"
        return Status.RUNNING

    def _learn(self) -> None:
        obj: SnapResult | None = self.read(TASK_OBJECT)
        learning = self.p.learning
        if learning is None or obj is None or obj.arm is None or obj.gestured is None or self.skill == "place":
            return
        if self.skill == "give" and self._held_before:
            return  # handed over what was held: no gesture chose it now
        learning.learn(obj.arm, obj.gestured, (obj.p_workplane[0], obj.p_workplane[1]))

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self.ports is not None and self.p.robot.state.busy:
            self.p.robot.stop()
