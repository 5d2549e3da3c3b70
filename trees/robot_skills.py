"""Robot skills in the tree: start on ``initialise``, poll in ``update``, stop the robot in
``terminate`` when interrupted. The work happens behind the robot port."""

from __future__ import annotations

from py_trees.common import Status

from skills.robot import SkillStatus
from skills.snap.goal import SnapResult
from trees.base import CellBehaviour


class RobotSkill(CellBehaviour):
    """Runs one robot skill.

    pick: the selected object ``/task/object`` (the whole selection: id, class, pose);
    place: at ``/task/spot`` (chosen by :class:`~trees.selection.ChooseSpot`);
    give: the held object, else ``/task/object`` (fetched first).
    SUCCESS/FAILURE: the skill's outcome (the reason goes to ``/task/failure``); RUNNING: moving.

    Blackboard: reads ``/task/object``, ``/task/spot``, ``/inputs/robot``; writes
    ``/task/failure``.
    """

    reads = ("/task/object", "/task/spot", "/inputs/robot")
    writes = ("/task/failure",)

    def __init__(self, skill: str, name: str | None = None) -> None:
        self.skill = skill
        super().__init__(name or f"Robot {skill}")

    def initialise(self) -> None:
        robot = self.p.robot
        obj: SnapResult | None = self.bb.get("/task/object")
        if self.skill == "pick":
            assert obj is not None, "pick without a selected object"
            robot.pick(obj)
        elif self.skill == "place":
            p_base, area_id = self.bb.get("/task/spot")
            robot.place(p_base, area_id)
        else:
            state = self.bb.get("/inputs/robot")
            robot.give(None if state is not None and state.holding is not None else obj)

    def update(self) -> Status:
        robot = self.p.robot
        status = robot.poll()
        if status is SkillStatus.SUCCEEDED:
            self.p.events.record("skill", skill=self.skill, ok=True, holding=robot.state.holding)
            return self.done(f"{self.skill} done")
        if status is SkillStatus.FAILED:
            reason = robot.failure.value if robot.failure else "unknown"
            self.p.events.record("skill", skill=self.skill, ok=False, reason=reason)
            return self.fail(self.p.cell.phrase("failed", reason=reason))
        self.feedback_message = f"{self.skill} running"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self.ports is not None and self.p.robot.state.busy:
            self.p.robot.stop()
