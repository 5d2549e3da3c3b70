"""The simulated cell in physics: pybullet (DIRECT: CPU only, no window) with the board, the
objects as boxes of their class's size, mass and friction, and a Franka Emika Panda at the
cell's robot mount (``robot.workplane_in_base``), driven joint by joint through its motors.

The world frame is the workplane frame: z up, the board's surface at z = 0. Time advances in
fixed steps of ``1 / STEP_HZ`` s; nothing is stepped while the arm is still and every object
rests (a resting world stays as it is, so an idle cell costs nothing), and an arm that moves
clear of everything else glides (:meth:`PhysicsCell.glide`): stepping it there would give what
its motors are told, as nothing can touch it.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.cell import CellConfig, WorldObject
from app.sim import panda

# Half pybullet's default 240 Hz: half the cost of a simulated second (12 ms of CPU, bench robot);
# 1.4 cm bolts are grasped, carried and put down as at 240 Hz (the grasp joint holds what the
# fingers close on), a neighbour 3 cm away stays put, the arm holds still within 1e-4 rad.
STEP_HZ = 120
GRAVITY = 9.81
BOARD_THICKNESS_M = 0.02
FINGER_FRICTION = 1.2
POSITION_GAIN = 1.0  # the motors' position error corrected in one step (at 120 Hz; 0.3 let the arm sag)
SOLVER_ITERATIONS = 10  # of pybullet's 50: a quarter of the cost, grasps and stacks as stable here
AT_REST_M_S = 0.005  # an object slower than this (and not spinning) rests
REST_CHECK_STEPS = 24  # a still world is looked for every 0.2 s (at 120 Hz), not every step
# The arm glides only this far (m) above everything else, bounding box to bounding box: beyond
# Bullet's contact threshold (pybullet's default contactBreakingThreshold, 0.02 m), so no
# contact point, not even a speculative one, could have formed while it glided.
GLIDE_GAP_M = 0.03
FINGER_SPEED_M_S = 0.1  # the fingers' motors move each finger at most this fast
_ARM = list(range(panda.ARM_JOINTS))
_FINGERS = {panda.FINGER_JOINTS[0]: "left", panda.FINGER_JOINTS[1]: "right"}  # link -> what touches


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """pybullet prints from C on import and on each connect ("pybullet build time ..." on
    standard error, "argv[0]=" on standard output): kept off ours, which may be a JSON
    report (Python's exceptions still come through)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
    finally:
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)


@dataclass(frozen=True)
class Body:
    """An object's rigid body: pybullet's id, its box (m: length along x, width across the
    fingers, height) and mass (kg)."""

    uid: int
    size: tuple[float, float, float]
    mass: float


class PhysicsCell:
    """The board, the objects and the Panda in one pybullet world.

    Attributes:
        bodies: object instance id -> :class:`Body`.
        arm: the Panda's body id.
        t: seconds simulated.
        solved: steps solved so far.
    """

    def __init__(self, cell: CellConfig, objects: Iterable[WorldObject], visuals: bool = False) -> None:
        """``visuals``: the Panda with its visual meshes, for a world that is rendered
        (:class:`~app.sim.rendering.CellRenderer`); without them it loads ten times faster and
        moves the same (see :func:`~app.sim.panda.urdf`)."""
        self.visuals = visuals
        with quiet():
            self.p = panda.connect()
            p = self.p
            p.setTimeStep(1.0 / STEP_HZ)
            p.setPhysicsEngineParameter(numSolverIterations=SOLVER_ITERATIONS)
            p.setGravity(0.0, 0.0, -GRAVITY)
            width, depth = cell.board.size
            board = p.createCollisionShape(p.GEOM_BOX, halfExtents=[width / 2, depth / 2, BOARD_THICKNESS_M / 2])
            self.board = p.createMultiBody(0.0, board, -1, [width / 2, depth / 2, -BOARD_THICKNESS_M / 2])
            mount = cell.robot.base_from_workplane.inverse()  # the base seen from the workplane
            self.base_position = mount.translation.tolist()
            self.base_orientation = mount.quaternion_xyzw.tolist()
            self.arm = p.loadURDF(panda.urdf(visuals), self.base_position, self.base_orientation, useFixedBase=True)
            self.kinematics = panda.PandaKinematics.shared(self.base_position, self.base_orientation)
        # No friction anchors on the fingers (the URDF gives them; Bullet's contacts then stick): the grasp joint
        # (attach) keeps a held object from creeping, and an anchored finger held an object let go of, pressed
        # into it, as if glued (tests/test_sim_robot.py). Objects have none either (pybullet's default).
        for finger in panda.FINGER_JOINTS:
            p.changeDynamics(self.arm, finger, lateralFriction=FINGER_FRICTION, spinningFriction=0.01, frictionAnchor=0)
        for j, q in enumerate(panda.READY):
            p.resetJointState(self.arm, j, float(q))
        for finger in panda.FINGER_JOINTS:
            p.resetJointState(self.arm, finger, panda.MAX_OPENING_M / 2)
        import pybullet

        cid = p._client  # the hot calls straight to pybullet (a BulletClient looks each name up per call)
        self._step = functools.partial(pybullet.stepSimulation, physicsClientId=cid)
        self._velocity = functools.partial(pybullet.getBaseVelocity, physicsClientId=cid)
        self._pose = functools.partial(pybullet.getBasePositionAndOrientation, physicsClientId=cid)
        self._contacts = functools.partial(pybullet.getContactPoints, physicsClientId=cid)
        self._motors = functools.partial(pybullet.setJointMotorControlArray, physicsClientId=cid)
        self.drive(panda.READY, np.zeros(panda.ARM_JOINTS))  # the motors hold the arm where it stands
        self.classes = cell.classes
        self.bodies: dict[str, Body] = {}
        self._ids: dict[int, str] = {}  # body id -> object id: what touches what, read every step
        self._awake: set[str] = set()  # objects that must not sleep (keep_awake)
        self._bodies_changed = 0  # objects added or taken away
        self._top: tuple[tuple[int, int | None, int], float | None] | None = None  # _others_top's, and when
        for o in objects:
            self.add(o)
        self.t = 0.0
        self.solved = 0  # steps solved (a still world's are skipped): while it stands, nothing moved
        self._still = False
        self._since_check = 0
        self._driven = False  # the last step's moving
        self._grasp: int | None = None  # the fixed joint holding a grasped object
        self._grasped: int | None = None  # the body it holds
        self._grasp_load_m_s2 = 0.0  # the hand's acceleration (m/s^2) beyond which the joint would give way
        self._finger_target = panda.MAX_OPENING_M / 2  # where the fingers' motors drive each finger (m)
        self._joint_names: list[str] = []
        self._shaped = [j for j in range(p.getNumJoints(self.arm)) if p.getCollisionShapeData(self.arm, j)]
        self._aabb = functools.partial(pybullet.getAABB, physicsClientId=cid)
        self._reset_joints = functools.partial(pybullet.resetJointStatesMultiDof, physicsClientId=cid)

    def add(self, o: WorldObject) -> Body:
        c = self.classes[o.class_id]
        length, width, height = c.size_m
        p = self.p
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[length / 2, width / 2, height / 2])
        uid = p.createMultiBody(c.mass_kg, shape, -1, [o.at[0], o.at[1], height / 2])
        p.changeDynamics(
            uid,
            -1,
            lateralFriction=c.friction,
            spinningFriction=0.001,
            activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING,  # a resting object costs nothing
        )
        self._sleep(uid)  # it lies still where it was put
        body = Body(uid, (length, width, height), c.mass_kg)
        self.bodies[o.id] = body
        self._ids[uid] = o.id
        self._bodies_changed += 1
        return body

    def close(self) -> None:
        """The world is done with: its client is emptied and given back (:func:`~app.sim.panda.release`)."""
        panda.release(self.p)  # the kinematics are shared (PandaKinematics.shared): they stay

    # -- reading --------------------------------------------------------------------------
    def position(self, object_id: str) -> NDArray[np.float64]:
        """Where the object's centre is (m, workplane frame)."""
        return np.array(self._pose(self.bodies[object_id].uid)[0])

    def yaw(self, object_id: str) -> float:
        q = self._pose(self.bodies[object_id].uid)[1]
        return float(self.p.getEulerFromQuaternion(q)[2])

    def resting(self, object_id: str) -> bool:
        v, w = self._velocity(self.bodies[object_id].uid)
        return math.hypot(*v) < AT_REST_M_S and math.hypot(*w) < 10 * AT_REST_M_S

    def joints(self) -> NDArray[np.float64]:
        return np.array([s[0] for s in self.p.getJointStates(self.arm, range(panda.ARM_JOINTS))])

    def opening(self) -> float:
        """The gripper's opening (m, both fingers)."""
        return float(sum(s[0] for s in self.p.getJointStates(self.arm, panda.FINGER_JOINTS)))

    def hand(self) -> NDArray[np.float64]:
        """Where the point between the fingertips is (m, workplane frame)."""
        return np.array(self.p.getLinkState(self.arm, panda.HAND_LINK, computeForwardKinematics=True)[4])

    def links(self) -> list[tuple[float, float, float]]:
        """The arm's shape (m, workplane frame): its base, the origins of links 1 to 7, the
        hand, and the point between the fingertips."""
        states = self.p.getLinkStates(self.arm, [*range(panda.ARM_JOINTS), panda.HAND_BODY_LINK, panda.HAND_LINK])
        return [tuple(self.base_position), *(tuple(s[4]) for s in states)]

    def joint_states(self) -> list[tuple[str, float]]:
        """Each moving joint's name (the URDF's) and position (rad; m for a finger)."""
        joints = [*range(panda.ARM_JOINTS), *panda.FINGER_JOINTS]
        if not self._joint_names:
            self._joint_names = [self.p.getJointInfo(self.arm, j)[1].decode() for j in joints]
        return [(name, float(s[0])) for name, s in zip(self._joint_names, self.p.getJointStates(self.arm, joints),
                                                       strict=True)]  # fmt: skip

    def touching(self, object_id: str) -> set[str]:
        """What touches the object: ``left``/``right`` (the fingers), ``arm`` (any other link),
        ``board``, or other objects' ids."""
        out = set()
        for c in self._contacts(bodyA=self.bodies[object_id].uid):
            other, link = c[2], c[4]
            if other == self.arm:
                out.add(_FINGERS.get(link, "arm"))
            elif other == self.board:
                out.add("board")
            elif other in self._ids:
                out.add(self._ids[other])
        return out

    def arm_touches_board(self) -> bool:
        """Whether a link of the arm or the hand touches the board (fingertips brushing it
        while they close on a flat object do not count)."""
        return any(c[3] not in panda.FINGER_JOINTS for c in self._contacts(bodyA=self.arm, bodyB=self.board))

    # -- acting ---------------------------------------------------------------------------
    def place_arm(self, q: NDArray[np.float64]) -> None:
        """The arm at joint angles ``q`` (rad) at once, without a motion, its motors holding
        it there: a scene set up before anything runs."""
        for j, angle in enumerate(q):
            self.p.resetJointState(self.arm, j, float(angle))
        self.drive(q, np.zeros(panda.ARM_JOINTS))
        self._still = False

    def drive(self, q: NDArray[np.float64], dq: NDArray[np.float64]) -> None:
        """The arm's motors toward ``q`` at ``dq`` (rad, rad/s), within the Panda's torques."""
        self._motors(
            self.arm, _ARM, self.p.POSITION_CONTROL, targetPositions=q.tolist(), targetVelocities=dq.tolist(),
            forces=[87.0] * 4 + [12.0] * 3, positionGains=[POSITION_GAIN] * panda.ARM_JOINTS,
            velocityGains=[1.0] * panda.ARM_JOINTS,
        )  # fmt: skip

    def attach(self, object_id: str, max_force_n: float) -> None:
        """The grasp established (both fingers on the object): the object follows the hand
        through a fixed joint that gives way beyond ``max_force_n`` (the grip's friction).
        Bullet's finger contacts alone let a light object creep out of a steady grip."""
        self.detach()
        p = self.p
        hand = p.getLinkState(self.arm, panda.HAND_LINK, computeForwardKinematics=True)
        at, turned = self._pose(self.bodies[object_id].uid)
        to_hand = p.invertTransform(hand[4], hand[5])
        offset, rotation = p.multiplyTransforms(to_hand[0], to_hand[1], at, turned)
        self._grasp = p.createConstraint(self.arm, panda.HAND_LINK, self.bodies[object_id].uid, -1, p.JOINT_FIXED,
                                         [0, 0, 0], offset, [0, 0, 0], rotation)  # fmt: skip
        p.changeConstraint(self._grasp, maxForce=max_force_n)
        self._grasped = self.bodies[object_id].uid
        self._grasp_load_m_s2 = max_force_n / self.bodies[object_id].mass - GRAVITY  # the joint gives way beyond

    @property
    def holding(self) -> bool:
        """Whether a grasp holds an object (:meth:`attach`)."""
        return self._grasp is not None

    def detach(self) -> None:
        if self._grasp is not None:
            self.p.removeConstraint(self._grasp)
            self._grasp = self._grasped = None

    def grip(self, opening_m: float, force_n: float) -> None:
        """The fingers toward ``opening_m`` (both together), pressing with at most ``force_n``;
        opening them lets go of what they held."""
        if opening_m > self.opening() + 0.001:
            self.detach()
        half = min(max(opening_m, 0.0), panda.MAX_OPENING_M) / 2
        self._finger_target = half
        for finger in panda.FINGER_JOINTS:
            self.p.setJointMotorControl2(self.arm, finger, self.p.POSITION_CONTROL, targetPosition=half,
                                         force=force_n, maxVelocity=FINGER_SPEED_M_S)  # fmt: skip
        self._still = False

    def keep_awake(self, object_id: str, awake: bool) -> None:
        """An object in the fingers must never fall asleep (Bullet would leave a sleeping body
        where it is as the hand moves off with it); on the board it may again."""
        p = self.p
        state = (
            p.ACTIVATION_STATE_DISABLE_SLEEPING | p.ACTIVATION_STATE_WAKE_UP
            if awake
            else p.ACTIVATION_STATE_ENABLE_SLEEPING
        )
        p.changeDynamics(self.bodies[object_id].uid, -1, activationState=state)
        (self._awake.add if awake else self._awake.discard)(object_id)

    def _sleep(self, uid: int) -> None:
        """Bullet stops solving the body until something touches it."""
        self.p.changeDynamics(uid, -1, activationState=self.p.ACTIVATION_STATE_SLEEP)

    def remove(self, object_id: str) -> None:
        """Take the object out of the world (an operator took it)."""
        self.detach()
        uid = self.bodies.pop(object_id).uid
        self._awake.discard(object_id)
        del self._ids[uid]
        self._bodies_changed += 1
        self.p.removeBody(uid)
        self._still = False

    @property
    def grasp_holds_m_s2(self) -> float:
        """How hard (m/s^2) the hand may accelerate before the grasp joint holding an object
        gives way (its force over the object's mass, less gravity); infinite holding nothing."""
        return self._grasp_load_m_s2 if self._grasp is not None else math.inf

    def clearance(self) -> float:
        """How far (m) the arm, with what the grasp joint holds, is above the board and every
        other object, bounding box to bounding box (the links that move; the base does not).
        0 when anything else may move into it: an object not at rest."""
        top = self._others_top()
        if top is None:
            return 0.0
        low = min(self._aabb(self.arm, j)[0][2] for j in self._shaped)
        if self._grasped is not None:
            low = min(low, self._aabb(self._grasped)[0][2])
        return max(low - top, 0.0)

    def _others_top(self) -> float | None:
        """The highest top (m) of the board's surface and every object the grasp joint does
        not hold; None while one of them moves. Worked out again only when they may have
        moved: a step solved, an object added or taken away, a grasp made or let go (a glide
        moves the arm and what it holds, nothing else)."""
        key = (self.solved, self._grasped, self._bodies_changed)
        if self._top is not None and self._top[0] == key:
            return self._top[1]
        top = 0.0  # the board's surface
        for oid, body in self.bodies.items():
            if body.uid == self._grasped:
                continue
            if not self.resting(oid):
                self._top = (key, None)
                return None
            top = max(top, self._aabb(body.uid)[1][2])
        self._top = (key, top)
        return top

    def glide(self, q: NDArray[np.float64], dq: NDArray[np.float64], seconds: float) -> None:
        """Advance ``seconds`` (whole steps) with the arm at ``q`` moving at ``dq`` at their end
        (rad, rad/s), its motors driving it on, and each finger on its way to where its motor
        drives it at :data:`FINGER_SPEED_M_S`, without solving anything: what stepping gives
        while the arm moves :meth:`clearance` above everything else (the motors track their
        command, what the grasp joint holds moves with the hand as the joint holds it, the rest
        sleeps where it lies, nothing can touch). The caller keeps it there (:data:`GLIDE_GAP_M`,
        :attr:`grasp_holds_m_s2`); stepping resumes from this state, velocities included."""
        n = round(seconds * STEP_HZ)
        if n <= 0:
            return
        self.t += n / STEP_HZ
        p = self.p
        carried = None
        if self._grasped is not None:  # where it sits in the hand now, kept as the hand moves
            hand = p.getLinkState(self.arm, panda.HAND_LINK, computeForwardKinematics=True)
            to_hand = p.invertTransform(hand[4], hand[5])
            carried = p.multiplyTransforms(to_hand[0], to_hand[1], *self._pose(self._grasped))
        self._reset_joints(self.arm, _ARM, [[float(a)] for a in q], targetVelocities=[[float(v)] for v in dq])
        self.drive(q, dq)
        if carried is not None and self._grasped is not None:
            hand = p.getLinkState(self.arm, panda.HAND_LINK, computeLinkVelocity=True, computeForwardKinematics=True)
            at, turned = p.multiplyTransforms(hand[4], hand[5], *carried)
            (lx, ly, lz), (wx, wy, wz), (vx, vy, vz) = np.subtract(at, hand[4]).tolist(), hand[7], hand[6]
            p.resetBasePositionAndOrientation(self._grasped, at, turned)  # moving as the hand: v + w x lever
            velocity = (vx + (wy * lz - wz * ly), vy + (wz * lx - wx * lz), vz + (wx * ly - wy * lx))
            p.resetBaseVelocity(self._grasped, velocity, hand[7])
        reach = FINGER_SPEED_M_S * n / STEP_HZ
        for finger in panda.FINGER_JOINTS:
            at = p.getJointState(self.arm, finger)[0]
            way = self._finger_target - at
            if abs(way) <= reach:
                p.resetJointState(self.arm, finger, self._finger_target, 0.0)
            else:
                towards = math.copysign(1.0, way)
                p.resetJointState(self.arm, finger, at + towards * reach, towards * FINGER_SPEED_M_S)
        self._still = False

    @property
    def still(self) -> bool:
        """Nothing moves: stepping would change nothing."""
        return self._still

    def step(self, seconds: float, moving: bool) -> None:
        """Advance ``seconds`` (rounded to whole steps). ``moving``: the arm or the gripper
        is being driven. Every ``REST_CHECK_STEPS``, and as soon as the arm and the gripper
        are no longer driven, the objects that rest (and are not in the fingers) are put to
        sleep, so that Bullet solves only what moves (it would wait 2 s of stepped rest, and
        a still world is not stepped); when the arm and the gripper are still and every
        object rests, nothing is stepped. An object the grasp joint holds
        up (its force beyond the object's weight) rests with the hand: in a still hand it
        stays where it is (Bullet's finger contacts against the joint rattle a light one there,
        a small bolt turning at up to 2 rad/s within a millimetre, for as long as it is held)."""
        n = round(seconds * STEP_HZ)
        if n <= 0:
            return
        self.t += n / STEP_HZ
        if moving:
            self._still = False
        elif self._still:
            return
        for _ in range(n):
            self._step()
        self.solved += n
        self._since_check += n
        stopped, self._driven = self._driven and not moving, moving
        if self._since_check >= REST_CHECK_STEPS or stopped:
            self._since_check = 0
            held = self._ids.get(self._grasped) if self._grasped is not None and self._grasp_load_m_s2 > 0 else None
            resting = [i for i in self.bodies if i == held or self.resting(i)]
            for i in resting:
                if i not in self._awake:
                    self._sleep(self.bodies[i].uid)
            self._still = not moving and len(resting) == len(self.bodies)
