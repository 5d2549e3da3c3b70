"""A simulated robot arm behind the robot port: skills take time on the clock, the gripper
holds one object, objects move in the world, failures can be injected."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from app.sim.world import World
from modalities.geometry.transform import RigidTransform
from skills.clock import Clock
from skills.robot import RobotFailure, RobotState, SkillStatus, Vec3
from skills.snap.goal import SnapResult

GRASP_TOLERANCE_M = 0.03  # the gripper closes on an object this close to where it was sent
MAX_HISTORY = 2000  # skills kept in ``history``: an hour's scenario is about 600


@dataclass
class SkillDurations:
    pick_s: float = 3.0
    place_s: float = 2.5
    give_s: float = 3.0  # the hand-over alone; fetching first adds pick_s


@dataclass
class Faults:
    """Injected failures: grasps of these objects fail, any grasp fails with ``grasp_fail_rate``
    (drawn from ``rng``); a reach limit from the base."""

    grasp_fails: set[str] = field(default_factory=set)
    reach_m: float = 0.95  # from the base; the default cell's board lies within it (corners 0.89 m)
    grasp_fail_rate: float = 0.0
    rng: Any = None  # np.random.Generator for grasp_fail_rate


class SimulatedRobot:
    def __init__(
        self,
        world: World,
        clock: Clock,
        base_from_workplane: RigidTransform,
        durations: SkillDurations | None = None,
        faults: Faults | None = None,
    ) -> None:
        self.world = world
        self.clock = clock
        self.base_from_workplane = base_from_workplane  # targets come in the workplane frame
        self.durations = durations or SkillDurations()
        self.faults = faults or Faults()
        self._status = SkillStatus.IDLE
        self._failure: RobotFailure | None = None
        self._skill: str | None = None
        self._done_at = 0.0
        self._finish: tuple[str, str | None, tuple[float, float] | None] | None = None
        # what each skill was sent and how it ended: {t, skill, target, area, ok, sent_class, sent_xy}
        # (sent_xy: where it was sent, workplane x, y; target: what it took, once it ends); the
        # latest MAX_HISTORY only: a cell runs for a shift
        self.history: list[dict[str, Any]] = []

    # -- the port ---------------------------------------------------------------------------
    def pick(self, target: SnapResult) -> None:
        if self._begin("pick", target.target_id, None, target.class_id, _xy(target.p_workplane)):
            return
        if self.world.held is not None:
            return self._fail_now(RobotFailure.ALREADY_HOLDING)
        self._go(target.p_workplane, self.durations.pick_s, ("pick", target.target_id, _xy(target.p_workplane)))

    def place(self, p_workplane: Vec3, area_id: str | None = None) -> None:
        if self._begin("place", self.world.held, area_id, None, _xy(p_workplane)):
            return
        if self.world.held is None:
            return self._fail_now(RobotFailure.NOT_HOLDING)
        self._go(p_workplane, self.durations.place_s, ("place", self.world.held, _xy(p_workplane)))

    def give(self, target: SnapResult | None = None) -> None:
        held = self.world.held
        target_id = target.target_id if target is not None else None
        sent_xy = _xy(target.p_workplane) if target is not None else None
        if self._begin("give", target_id or held, None, target.class_id if target is not None else None, sent_xy):
            return
        if target is None or target_id == held:
            if held is None:
                return self._fail_now(RobotFailure.NOT_HOLDING)
            self._go(None, self.durations.give_s, ("give", held, None))
        elif held is not None:
            self._fail_now(RobotFailure.ALREADY_HOLDING)
        else:
            p_workplane = target.p_workplane
            self._go(p_workplane, self.durations.pick_s + self.durations.give_s, ("give", target_id, _xy(p_workplane)))

    def stop(self) -> None:
        if self._status is SkillStatus.RUNNING:
            self._finish = None
            self._end(False, RobotFailure.ABORTED)

    def poll(self) -> SkillStatus:
        if self._status is SkillStatus.RUNNING and self.clock() >= self._done_at:
            assert self._finish is not None
            self._complete(*self._finish)
        return self._status

    @property
    def failure(self) -> RobotFailure | None:
        return self._failure

    @property
    def state(self) -> RobotState:
        held = self.world.held
        held_class = self.world.objects[held].class_id if held is not None else None
        return RobotState(self._status is SkillStatus.RUNNING, held, self._skill, held_class)

    # -- simulation -------------------------------------------------------------------------
    def _begin(self, skill: str, target: str | None, area: str | None, sent_class: str | None = None,
               sent_xy: tuple[float, float] | None = None) -> bool:  # fmt: skip
        """Start bookkeeping; True when the robot is busy (the new skill fails at once)."""
        if self._status is SkillStatus.RUNNING:
            self._failure = RobotFailure.BUSY
            return True
        self._skill = skill
        self._status = SkillStatus.RUNNING
        self._failure = None
        self.history.append({"t": self.clock(), "skill": skill, "target": target, "area": area, "ok": None,
                             "sent_class": sent_class, "sent_xy": sent_xy})  # fmt: skip
        del self.history[:-MAX_HISTORY]  # a shift's worth of skills is plenty; memory stays flat
        return False

    def _go(
        self, p_workplane: Vec3 | None, duration: float, finish: tuple[str, str | None, tuple[float, float] | None]
    ) -> None:
        if p_workplane is not None:
            x, y, _ = self.base_from_workplane.apply(p_workplane).tolist()  # the one conversion: where the arm reaches
            if math.hypot(x, y) > self.faults.reach_m:
                return self._fail_now(RobotFailure.UNREACHABLE)
        self._done_at = self.clock() + duration
        self._finish = finish

    def _complete(self, skill: str, target: str | None, xy: tuple[float, float] | None) -> None:
        w = self.world
        if skill in ("pick", "give") and xy is not None:  # fetch from the board
            named = w.objects.get(target) if target is not None else None
            near = named is not None and named.state == "table" and _dist(named.xy, xy) <= GRASP_TOLERANCE_M
            found = named if near else w.nearest_on_table(xy, GRASP_TOLERANCE_M)  # the one meant, else what is there
            f = self.faults
            unlucky = f.grasp_fail_rate > 0 and f.rng is not None and f.rng.random() < f.grasp_fail_rate
            if found is None or found.id in f.grasp_fails or unlucky:
                return self._end(False, RobotFailure.GRASP_FAILED)
            found.state = "held"
            target = found.id
            self.history[-1]["target"] = found.id
        if skill == "place" and target is not None and xy is not None:
            w.objects[target].xy = xy
            w.objects[target].state = "table"
        if skill == "give" and target is not None:
            w.objects[target].state = "given"
        self._end(True, None)

    def _fail_now(self, failure: RobotFailure) -> None:
        self._end(False, failure)

    def _end(self, ok: bool, failure: RobotFailure | None) -> None:
        self._status = SkillStatus.SUCCEEDED if ok else SkillStatus.FAILED
        self._failure = failure
        self._skill = None
        if self.history:
            self.history[-1]["ok"] = ok


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _xy(p_workplane: Vec3) -> tuple[float, float]:
    return p_workplane[0], p_workplane[1]
