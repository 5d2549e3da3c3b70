"""The simulated robot behind the robot port: a Franka Emika Panda in physics
(:mod:`app.sim.physics`), moved along joint-space trajectories within its limits
(:mod:`app.sim.panda`), grasping with its fingers' width and force.

Each skill is a list of phases run in turn as the clock advances (each :meth:`poll` steps the
physics up to the clock):

- pick: the gripper opens while the hand goes above the object (10 cm), descends, closes with
  the goal's width and force, lifts; it holds what lies between both fingers when lifted
  (the fingers' contacts decide, not the plan; once both touch, a joint that gives way beyond
  the grip's friction keeps the object in the hand), else "the grasp failed" or "the object
  slipped";
- place: above the spot, down until the held object is just above the board, open wider than
  its diagonal (so that it cannot wedge itself across the fingers as it drops), up once it
  rests there (the object let go of may lean on a finger on the way: only the fingers holding
  it when the hand is up is a failure);
- give: (a pick first when the object lies on the board) the hand goes to the hand-over
  pose in front of the operator, who takes the object after ``TAKE_S``.

A target the Panda cannot reach with a top-down grasp is refused before anything moves. A
stop ends the skill at once (ABORTED) and the arm decelerates along its path within its
limits, then holds (IEC 60204-1 category 2); nothing resumes by itself. An arm link that
touches the board stops the skill too ("the arm touched the board"). The world
(:class:`~app.sim.world.World`: what the simulated camera and detector see) follows the
physics after each poll: an object knocked over lies where physics left it.
"""

from __future__ import annotations

import functools
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.cell import CellConfig, WorldObject
from app.sim import panda, physics
from app.sim.physics import STEP_HZ, PhysicsCell
from app.sim.world import World
from modalities.cell import ObjectClass
from skills.clock import Clock
from skills.robot import ArmPose, RobotFailure, RobotState, SkillStatus, Vec3
from skills.snap.goal import SnapResult

MAX_HISTORY = 2000  # skills kept in ``history``: an hour's scenario is about 600
APPROACH_M = 0.10  # pre-grasp and retreat: this far above the grasp
SPEED_SCALE = 0.6  # of the Panda's joint velocity and acceleration limits (MoveIt's scaling factors)
GRIP_S = 0.4  # the fingers closing or opening
TAKE_S = 1.0  # the simulated operator takes a handed-over object after this long
HANDOVER_REACH_M = 0.60  # the hand-over pose: this far from the base towards the operator ...
HANDOVER_HEIGHT_M = 0.30  # ... this high above the board
SLIPPED_FRICTION = 0.002  # an injected grasp failure: the object's friction while grasped (bullet multiplies the two)
MOVED_M = 0.005  # an object not touched by the skill that moved farther than this was knocked
# The fingertips reach this far below the point between them (the hand's point; measured on the
# URDF's collision meshes, top-down). Grasped at 8 mm they stood on the board, and an arm a
# fraction of a millimetre lower pressed them into it: their friction held the fingers open.
FINGERTIP_DEPTH_M = 0.00825
FINGERTIP_CLEARANCE_M = 0.001


@dataclass
class Faults:
    """Injected failures: grasps of these objects fail (the object turns slippery while
    grasped), any grasp fails with ``grasp_fail_rate`` (drawn from ``rng``)."""

    grasp_fails: set[str] = field(default_factory=set)
    grasp_fail_rate: float = 0.0
    rng: Any = None  # np.random.Generator for grasp_fail_rate


def _locked(method: Callable[..., Any]) -> Callable[..., Any]:
    """One caller at a time: pybullet's client is not thread-safe, and a ROS node serves its
    three actions on three threads."""

    @functools.wraps(method)
    def call(self: SimulatedRobot, *args: Any, **kwargs: Any) -> Any:
        with self._lock:
            return method(self, *args, **kwargs)

    return call


@dataclass
class _Phase:
    """One step of a skill: a motion to joint angles (``goal``), a grip, a wait, or a check
    (``check`` returns a failure to end the skill with, or None)."""

    kind: str  # move | grip | wait | check
    goal: NDArray[np.float64] | None = None
    carries: bool = True  # a move or wait with an object held carries it (False: it was let go of)
    opening: float = 0.0
    force: float = 0.0
    seconds: float = 0.0
    check: Callable[[], RobotFailure | None] | None = None


class SimulatedRobot:
    """The robot port on a simulated Panda.

    Attributes:
        history: what each skill was sent and how it ended ({t, skill, target, area, ok,
            reason, sent_class, sent_xy}; sent_xy: where it was sent, workplane x, y;
            target: what it took, once it ends); the latest ``MAX_HISTORY`` only.
        stops: per stop of a moving arm, how far the hand travelled after it (m).
    """

    def __init__(self, world: World, clock: Clock, cell: CellConfig, faults: Faults | None = None,
                 visuals: bool = False, glide: bool = True) -> None:  # fmt: skip
        """``visuals``: the Panda with its meshes, for a world that is rendered. ``glide``: the
        arm's moves clear of everything else skip the physics they do not need
        (:meth:`~app.sim.physics.PhysicsCell.glide`); False solves every step."""
        self._lock = threading.RLock()
        self.world = world
        self.clock = clock
        self.cell = cell
        self.faults = faults or Faults()
        objects = [WorldObject(o.id, o.class_id, o.xy) for o in world.objects.values() if o.state == "table"]
        self.physics = PhysicsCell(cell, objects, visuals)  # with visuals: a world the camera renders
        self.history: list[dict[str, Any]] = []
        self.stops: list[float] = []
        self._t = clock()
        self._status = SkillStatus.IDLE
        self._failure: RobotFailure | None = None
        self._skill: str | None = None
        self._phases: list[_Phase] = []
        self._phase_started = 0.0
        self._motion: panda.Motion | None = None
        self._hold = self.physics.joints()
        self._held: str | None = None
        self._grasping: str | None = None  # the object the fingers close on, during a pick
        self._grip_force = 0.0  # N, the pick's
        self._injected = False  # the object grasped now was made to slip (Faults)
        self._stopped_hand: NDArray[np.float64] | None = None
        self._lying: dict[str, NDArray[np.float64]] = {}  # where each object lay when the skill began
        self._synced = -1  # the physics' solved steps when the world last followed it
        self._glide = glide
        self._glide_from = 0.0  # the clock's time before which the arm cannot be clear enough to glide
        self.glided_steps = 0  # steps glided over, of ...
        self.moving_steps = 0  # ... the steps the arm moved

    # -- the port ---------------------------------------------------------------------------
    @_locked
    def pick(self, target: SnapResult) -> None:
        if self._begin("pick", target.target_id, None, target.class_id, _xy(target.p_workplane)):
            return
        if self._held is not None:
            return self._end(False, RobotFailure.ALREADY_HOLDING)
        self._start(self._pick_phases(target))

    @_locked
    def place(self, p_workplane: Vec3, area_id: str | None = None) -> None:
        if self._begin("place", self._held, area_id, None, _xy(p_workplane)):
            return
        if self._held is None:
            return self._end(False, RobotFailure.NOT_HOLDING)
        self._start(self._place_phases(_xy(p_workplane)))

    @_locked
    def give(self, target: SnapResult | None = None) -> None:
        held = self._held
        target_id = target.target_id if target is not None else None
        sent_xy = _xy(target.p_workplane) if target is not None else None
        if self._begin("give", target_id or held, None, target.class_id if target is not None else None, sent_xy):
            return
        if target is None or target_id == held:
            if held is None:
                return self._end(False, RobotFailure.NOT_HOLDING)
            self._start(self._give_phases())
        elif held is not None:
            self._end(False, RobotFailure.ALREADY_HOLDING)
        else:
            fetch = self._pick_phases(target)
            if fetch is not None:
                give = self._give_phases()
                self._start(None if give is None else fetch + give)

    @_locked
    def stop(self) -> None:
        if self._status is SkillStatus.RUNNING:
            self._phases = []
            o = self._grasping
            if o is not None and self.physics.holding:  # stopped mid-pick with the object in the fingers: held
                self._grasping, self._held = None, o
                self.world.objects[o].state = "held"
                self._restore_friction(o)
            if self._motion is not None:
                self._motion.stop(self._t)
                self._stopped_hand = self.physics.hand()
            self._end(False, RobotFailure.ABORTED)

    @_locked
    def poll(self) -> SkillStatus:
        self._advance(self.clock())
        return self._status

    @property
    def failure(self) -> RobotFailure | None:
        return self._failure

    @property
    @_locked
    def state(self) -> RobotState:
        held = self._held
        held_class = self.world.objects[held].class_id if held is not None else None
        return RobotState(self._status is SkillStatus.RUNNING, held, self._skill, held_class)

    @_locked
    def close(self) -> None:
        """The physics world is done with (its client goes back for the next one to use)."""
        self.physics.close()

    @_locked
    def arm_pose(self) -> ArmPose:
        """Where the Panda is now, as physics has it (:class:`~skills.robot.ShowsArm`)."""
        p = self.physics
        links = tuple(tuple(round(c, 4) for c in link) for link in p.links())
        return ArmPose(links, tuple(p.joint_states()), round(p.opening(), 4), self._held)  # type: ignore[arg-type]

    # -- planning ---------------------------------------------------------------------------
    def _approach(self, x: float, y: float, z: float, yaw: float,
                  start: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:  # fmt: skip
        """Joint angles with a top-down hand (either way round) at ``(x, y, z)`` and
        ``APPROACH_M`` straight above it, reached from there along the vertical, the pose
        above reachable from ``start`` clear of the board (through the ready pose if need
        be); None when the Panda cannot."""
        k = self.physics.kinematics
        rise = [(x, y, z + APPROACH_M * f) for f in (0.25, 0.5, 0.75, 1.0)]
        for turn in (0.0, math.pi):
            orientation = panda.top_down(k.p, yaw + turn)
            for at in k.solutions((x, y, z), orientation, seed=start):
                above = k.along(at, rise, orientation)
                if above is not None and self._route(start, above) is not None:
                    return at, above
        return None

    def _route(self, start: NDArray[np.float64], goal: NDArray[np.float64]) -> list[NDArray[np.float64]] | None:
        """Joint-space waypoints from ``start`` to ``goal`` clear of the board: straight, or
        through the ready pose; None when neither is clear."""
        k = self.physics.kinematics
        if k.clear(start, goal):
            return [goal]
        if k.clear(start, panda.READY) and k.clear(panda.READY, goal):
            return [panda.READY.copy(), goal]
        return None

    def _pick_phases(self, target: SnapResult) -> list[_Phase] | None:
        """Above, down, close, up; None (the skill has failed) when the Panda cannot: a class
        it does not know (REFUSED) or cannot grasp, or a target out of its reach."""
        c = self.cell.classes.get(target.class_id or "")
        if c is None:
            self._end(False, RobotFailure.REFUSED)
            return None
        if not c.graspable:
            self._end(False, RobotFailure.NOT_GRASPABLE)
            return None
        x, y = _xy(target.p_workplane)
        named = self.world.objects.get(target.target_id)
        yaw = self.physics.yaw(named.id) if named is not None and named.id in self.physics.bodies else 0.0
        poses = self._approach(x, y, _grasp_z(c), yaw, self._rest())
        if poses is None:
            self._end(False, RobotFailure.UNREACHABLE)
            return None
        at, above = poses
        opening = _opening(c)
        self._grip_force = c.grasp_force_n
        closing = max(min(c.grasp_width_m, c.size_m[1]) - 0.002, 0.0)  # 2 mm inside: the fingers press
        return [
            _Phase("grip", opening=opening, force=c.grasp_force_n),
            _Phase("move", goal=above),
            _Phase("move", goal=at),
            _Phase("check", check=lambda: self._close_on(target)),
            _Phase("grip", opening=closing, force=c.grasp_force_n, seconds=GRIP_S),
            _Phase("check", check=self._grasped),
            _Phase("move", goal=above),
            _Phase("check", check=self._lifted),
        ]

    def _place_phases(self, xy: tuple[float, float]) -> list[_Phase] | None:
        assert self._held is not None
        c = self.cell.classes[self.world.objects[self._held].class_id]
        release_z = _grasp_z(c) + 0.004  # the held object just above the board
        yaw = self.physics.yaw(self._held)
        poses = self._approach(xy[0], xy[1], release_z, yaw, self._rest())
        if poses is None:
            self._end(False, RobotFailure.UNREACHABLE)
            return None
        down, above = poses
        return [
            _Phase("move", goal=above),
            _Phase("move", goal=down),
            _Phase("grip", opening=_letting_go(c), force=c.grasp_force_n, seconds=GRIP_S),
            _Phase("move", goal=above, carries=False),  # let go of: it may lean on a finger, and falls
            _Phase("check", check=self._released),
        ]

    def _give_phases(self) -> list[_Phase] | None:
        base = np.asarray(self.physics.base_position[:2])
        towards = np.asarray(self.cell.operator.position) - base
        xy = base + towards / max(float(np.linalg.norm(towards)), 1e-9) * HANDOVER_REACH_M
        yaw = math.atan2(towards[1], towards[0])
        k = self.physics.kinematics
        handover = k.inverse((float(xy[0]), float(xy[1]), HANDOVER_HEIGHT_M), panda.top_down(k.p, yaw), seed=self._hold)
        if handover is None:
            self._end(False, RobotFailure.UNREACHABLE)
            return None
        return [
            _Phase("move", goal=handover),
            _Phase("wait", seconds=TAKE_S),
            _Phase("check", check=self._taken),
            _Phase("grip", opening=panda.MAX_OPENING_M, force=20.0, seconds=GRIP_S),
        ]

    # -- the skills' checks ------------------------------------------------------------------
    def _close_on(self, target: SnapResult) -> RobotFailure | None:
        """Before closing: an injected grasp failure makes what lies there slippery."""
        between = self._between_fingers()
        f = self.faults
        unlucky = f.grasp_fail_rate > 0 and f.rng is not None and f.rng.random() < f.grasp_fail_rate
        self._injected = between is not None and (between in f.grasp_fails or unlucky)
        if self._injected:
            assert between is not None
            self.physics.p.changeDynamics(self.physics.bodies[between].uid, -1, lateralFriction=SLIPPED_FRICTION)
        self._grasping = between
        if between is not None:
            self.physics.keep_awake(between, True)
        return None

    def _between_fingers(self) -> str | None:
        """The object nearest the point between the fingertips, when it lies within its own
        half-size of it (what the fingers will close on)."""
        hand = self.physics.hand()
        best, best_d = None, math.inf
        for oid, body in self.physics.bodies.items():
            d = float(np.linalg.norm(self.physics.position(oid)[:2] - hand[:2]))
            if d < best_d and d <= max(body.size[0], body.size[1]) / 2:
                best, best_d = oid, d
        return best

    def _grasped(self) -> RobotFailure | None:
        """Both fingers on the object; else they close on, with the same force, until they
        touch something (the goal's width was wrong: a misdetected class), which decides."""
        o = self._grasping
        if o is not None and {"left", "right"} <= self.physics.touching(o):
            self._hold_grip()
            return None
        self._phases[1:1] = [_Phase("grip", opening=0.0, force=self._grip_force, seconds=GRIP_S),
                             _Phase("check", check=self._closed_on_it)]  # fmt: skip
        return None

    def _closed_on_it(self) -> RobotFailure | None:
        o = self._grasping
        if o is None or not {"left", "right"} <= self.physics.touching(o):
            self._restore_friction()
            return RobotFailure.GRASP_FAILED
        self._hold_grip()
        return None

    def _hold_grip(self) -> None:
        """The fingers stay where they closed on the object (1 mm in), pressing with the goal's
        force, and the grasp holds what both fingers closed on up to its friction: both
        fingers' friction coefficient times the force, less for an object made to slip."""
        self.physics.grip(max(self.physics.opening() - 0.001, 0.0), self._grip_force)
        o = self._grasping
        if o is not None and not self._injected:
            friction = self.cell.classes[self.world.objects[o].class_id].friction
            self.physics.attach(o, 2 * friction * physics.FINGER_FRICTION * self._grip_force)

    def _lifted(self) -> RobotFailure | None:
        o = self._grasping
        self._grasping = None
        assert o is not None
        body = self.physics.bodies[o]
        held = {"left", "right"} <= self.physics.touching(o) and self.physics.position(o)[2] > body.size[2] / 2 + 0.03
        if held:
            self._held = o
        else:
            self.physics.detach()
        self._restore_friction(o)
        if not held:  # an injected failure is said as the teleporting robot said it
            return RobotFailure.GRASP_FAILED if self._injected else RobotFailure.SLIPPED
        self.world.objects[o].state = "held"
        if self.history:
            self.history[-1]["target"] = o
        return None

    def _dropped(self, o: str) -> None:
        """The held object left the fingers: it is on the board (wherever it fell), the skill
        ends and the arm comes to rest."""
        self.physics.detach()
        self._phases = []
        if self._motion is not None:
            self._motion.stop(self._t)
        self._held = None
        self.world.objects[o].state = "table"
        self.physics.keep_awake(o, False)

    def _restore_friction(self, o: str | None = None) -> None:
        """The object's own friction back after a grasp (it is asleep again unless held)."""
        o = o or self._grasping
        if o is None or o not in self.physics.bodies:
            return
        if o != self._held:
            self.physics.keep_awake(o, False)
        c = self.cell.classes[self.world.objects[o].class_id]
        self.physics.p.changeDynamics(self.physics.bodies[o].uid, -1, lateralFriction=c.friction)

    def _released(self) -> RobotFailure | None:
        """After the hand went up from the open fingers: the object stayed below (on the
        board, or on what it was put on)."""
        o = self._held
        assert o is not None
        if self.physics.touching(o) & {"left", "right"}:
            return RobotFailure.GRASP_FAILED  # it went up with the hand: still in the fingers
        self._held = None
        self.world.objects[o].state = "table"
        self.physics.keep_awake(o, False)
        return None

    def _taken(self) -> RobotFailure | None:
        o = self._held
        assert o is not None
        self.physics.remove(o)
        self._held = None
        self.world.objects[o].state = "given"
        return None

    # -- running -----------------------------------------------------------------------------
    def _begin(self, skill: str, target: str | None, area: str | None, sent_class: str | None = None,
               sent_xy: tuple[float, float] | None = None) -> bool:  # fmt: skip
        """Start bookkeeping; True when the robot is busy (the new skill fails at once)."""
        self._advance(self.clock())
        if self._status is SkillStatus.RUNNING:
            self._failure = RobotFailure.BUSY
            return True
        self._skill = skill
        self._status = SkillStatus.RUNNING
        self._failure = None
        self.history.append({"t": self.clock(), "skill": skill, "target": target, "area": area, "ok": None,
                             "reason": None, "sent_class": sent_class, "sent_xy": sent_xy, "knocked": []})  # fmt: skip
        self._lying = {oid: self.physics.position(oid) for oid in self.physics.bodies if oid != self._held}
        del self.history[:-MAX_HISTORY]  # a shift's worth of skills is plenty; memory stays flat
        return False

    def _start(self, phases: list[_Phase] | None) -> None:
        """Run ``phases``, each move routed clear of the board from where the one before
        ends (refused, UNREACHABLE, before anything moves when one cannot be)."""
        if phases is None:
            return  # refused while planning (the skill has ended)
        routed: list[_Phase] = []
        at = self._rest()
        for phase in phases:
            if phase.kind != "move":
                routed.append(phase)
                continue
            assert phase.goal is not None
            route = self._route(at, phase.goal)
            if route is None:
                return self._end(False, RobotFailure.UNREACHABLE)
            routed += [_Phase("move", goal=q, carries=phase.carries) for q in route]
            at = phase.goal
        self._phases = routed
        self._enter(self._t)

    def _rest(self) -> NDArray[np.float64]:
        """Where the arm is, or comes to rest when a stopped motion ends."""
        if self._motion is None:
            return self._hold
        return self._motion.rest()

    def _enter(self, now: float) -> None:
        """Begin the first phase (its motion from where the arm is now), or end the skill."""
        while self._phases:
            phase = self._phases[0]
            self._phase_started = now
            if phase.kind == "move":
                assert phase.goal is not None
                start = self._hold if self._motion is None else self._motion.at(now)[0]
                trajectory = panda.Trajectory.plan(start, phase.goal, panda.MAX_VELOCITY * SPEED_SCALE,
                                                   panda.MAX_ACCELERATION * SPEED_SCALE)  # fmt: skip
                self._motion = panda.Motion(
                    trajectory, now, trajectory.accel / SPEED_SCALE
                )  # stops: at the full limits
                return
            if phase.kind == "grip":
                self.physics.grip(phase.opening, phase.force)
                if phase.seconds > 0:
                    return
            elif phase.kind == "wait":
                return
            elif phase.kind == "check":
                assert phase.check is not None
                failure = phase.check()
                if failure is not None:
                    self._phases = []
                    return self._end(False, failure)
            self._phases.pop(0)
        if self._status is SkillStatus.RUNNING:
            self._end(True, None)

    def _advance(self, until: float) -> None:
        """Step the physics from the last poll to ``until``, running the phases."""
        dt = 1.0 / STEP_HZ
        while self._t + dt <= until + 1e-9:
            if self._motion is None and not self._phases and self.physics.still:  # nothing can change: skip ahead
                steps = int((until + 1e-9 - self._t) / dt)
                self.physics.step(steps * dt, moving=False)
                self._t += steps * dt
                break
            motion = self._motion
            if motion is not None:
                n = self._glide_steps(motion, until)
                self.moving_steps += max(n, 1)
                if n > 0:  # the motors (the target's velocity fed forward) keep the arm a step ahead of
                    self._t += n * dt  # its command: where stepping leaves it, to 1 % of a step on every joint
                    self.physics.glide(*motion.at(self._t + dt), n * dt)
                    self.glided_steps += n
                    continue
            now = self._t + dt
            if motion is not None:
                q, dq = motion.at(now)
                self.physics.drive(q, dq)
                if motion.done(now):
                    self._hold, self._motion = q, None
                    self.physics.drive(q, np.zeros(panda.ARM_JOINTS))  # held there by the motors from now on
                    if motion.stopped_at is not None and self._stopped_hand is not None:
                        self.physics.step(dt, moving=True)
                        self.stops.append(float(np.linalg.norm(self.physics.hand() - self._stopped_hand)))
                        self._stopped_hand = None
                        self._t = now
                        continue
            self.physics.step(dt, moving=motion is not None or self._gripping())
            self._t = now
            if self._status is SkillStatus.RUNNING and self._phases:
                self._run_phase(now)
        self._sync_world()

    def _glide_steps(self, motion: panda.Motion, until: float) -> int:
        """How many steps the arm may glide from now (0: step them): as many as it cannot use
        to close its gap above everything else to ``GLIDE_GAP_M`` (:meth:`Motion.reach_s`),
        ending at ``until`` at the latest and a step before the motion does (its end is
        stepped as always). 0 for a motion that could shake a held object out of the grasp
        joint, or while something else moves (the clearance is 0 then)."""
        if not self._glide or self._t < self._glide_from or motion.top_accel_m_s2 > self.physics.grasp_holds_m_s2:
            return 0
        dt = 1.0 / STEP_HZ
        room = min(until + 1e-9 - self._t, motion.ends_at() - self._t - dt)
        if room < 2 * dt:
            return 0
        gap = self.physics.clearance() - physics.GLIDE_GAP_M
        if gap <= 0:  # not before it could have climbed clear (something else may be moving: a while)
            self._glide_from = self._t + max(motion.reach_s(self._t, -gap), physics.REST_CHECK_STEPS * dt / 2)
            return 0
        n = int(min(room, motion.reach_s(self._t, gap)) * STEP_HZ)
        return n if n >= 2 else 0

    def _gripping(self) -> bool:
        """The fingers or the arm are being driven. A wait (the hand held still at the
        hand-over, the object in it) is not: physics steps it only until everything rests."""
        return bool(self._phases) and self._phases[0].kind in ("grip", "move")

    def _run_phase(self, now: float) -> None:
        phase = self._phases[0]
        held = self._held
        if held is not None and phase.kind in ("move", "wait") and phase.carries:
            touching = self.physics.touching(held)
            if not {"left", "right"} <= touching and "board" not in touching:  # on the board: being set down
                self._dropped(held)  # it fell out of the fingers on the way
                return self._end(False, RobotFailure.SLIPPED)
        if phase.kind == "move":
            if self.physics.arm_touches_board():
                self._phases = []
                if self._motion is not None:
                    self._motion.stop(now)
                return self._end(False, RobotFailure.COLLISION)
            if self._motion is not None:
                return
        elif now - self._phase_started < phase.seconds:
            return
        self._phases.pop(0)
        self._enter(now)

    def _sync_world(self) -> None:
        """The world as physics left it: objects on the board where they lie (read again
        only when a step was solved since). An object the world gained (a live camera's
        robot sees new ones) joins the physics."""
        moved = self.physics.solved != self._synced
        self._synced = self.physics.solved
        for o in list(self.world.objects.values()):
            if o.id not in self.physics.bodies:
                if o.state == "table" and o.class_id in self.cell.classes:
                    self.physics.add(WorldObject(o.id, o.class_id, o.xy))
            elif moved and o.state == "table" and o.id != self._grasping:
                p = self.physics.position(o.id)
                o.xy = (float(p[0]), float(p[1]))

    def _end(self, ok: bool, failure: RobotFailure | None) -> None:
        self._status = SkillStatus.SUCCEEDED if ok else SkillStatus.FAILED
        self._failure = failure
        self._skill = None
        if self.history:
            entry = self.history[-1]
            entry["ok"] = ok
            entry["reason"] = None if failure is None else failure.value
            entry["knocked"] = sorted(  # objects the skill did not take that moved: knocked from where they lay
                oid for oid, p in self._lying.items()
                if oid in self.physics.bodies and oid not in (entry["target"], self._held)
                and float(np.linalg.norm(self.physics.position(oid)[:2] - p[:2])) > MOVED_M
            )  # fmt: skip


def _grasp_z(c: ObjectClass) -> float:
    """The hand's height over the board (m) where it grasps an object of class ``c``: its
    middle, the fingertips ``FINGERTIP_CLEARANCE_M`` clear of the board (a flat object is
    grasped higher than its middle)."""
    return max(c.size_m[2] / 2, FINGERTIP_DEPTH_M + FINGERTIP_CLEARANCE_M)


def _opening(c: ObjectClass) -> float:
    """The gripper open around an object of class ``c`` (2 cm wider), on the way down and to let go."""
    return min(c.size_m[1] + 0.02, panda.MAX_OPENING_M)


def _letting_go(c: ObjectClass) -> float:
    """The gripper opened to let go of an object of class ``c``: 1 cm wider than its diagonal
    (as wide as the hand opens, at most), so that a long object turning as it drops cannot
    wedge itself across the open fingers (measured: a 4 cm bolt let go at 3.4 cm turned 34
    degrees, jammed between them and went up with the hand)."""
    length, width, _ = c.size_m
    return min(max(math.hypot(length, width) + 0.01, _opening(c)), panda.MAX_OPENING_M)


def _xy(p_workplane: Vec3) -> tuple[float, float]:
    return p_workplane[0], p_workplane[1]
