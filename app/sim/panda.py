"""A Franka Emika Panda's motion: its limits, inverse kinematics for top-down grasps, and
joint-space trajectories that keep every joint within its velocity and acceleration limits,
with a controlled stop (IEC 60204-1 category 2: decelerate along the path, then hold).

The kinematics are pybullet's, on the Panda URDF that ``pybullet_data`` ships, in a physics
client of their own (nothing there collides), so asking whether a pose is reachable never
moves the simulated arm.
"""

from __future__ import annotations

import atexit
import functools
import math
import re
import shutil
import tempfile
import threading
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from modalities.cell import MAX_OPENING_M as MAX_OPENING_M  # the hand fully open (the cell file checks widths)

ARM_JOINTS = 7
# Franka Emika's datasheet (Panda, joint space): rad/s and rad/s^2 for joints 1..7
MAX_VELOCITY = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
MAX_ACCELERATION = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])  # franka's "ready" pose
# Out of a camera's way behind the robot: turned away from the board, reaching back low (the hand
# about 0.1 m above the table, 0.7 m behind the base), below the lines of sight onto the board.
# The rendered recording is made with the arm parked so (as a cell is calibrated): at READY the
# default cell's Panda, standing between the camera and the board, hides half of it.
PARKED = np.array([2.85, 1.0, 0.0, -1.0, 0.0, 1.5, math.pi / 4])
SEEDS = np.random.default_rng(0).uniform(LOWER, UPPER, size=(12, 7))  # the IK's further starts (fixed)
HAND_LINK = 11  # panda_grasptarget: between the fingertips
HAND_BODY_LINK = 8  # panda_hand: the gripper's body, where the fingers sit
FINGER_JOINTS = (9, 10)
REACH_TOLERANCE_M = 0.005  # an IK solution this far from the asked position is not a solution (m)
# pybullet's IK is damped least squares, its damping 0.5 when none is given. So damped it stays
# near where it starts (the solution nearest the arm's own pose: the short move), but 100
# iterations from 2.5 cm off still leave a centimetre, and a solve took four rounds of them.
# The first round keeps pybullet's damping; the rounds after it finish at 0.03, from there to a
# micrometre, where the solver stops. (Damped at 0.03 from the start it jumps to solutions
# farther off: picks of up to 4.9 s instead of 3.0 in ``bench robot``.)
IK_DAMPING_FIRST = 0.5
IK_DAMPING = 0.03
CLEARANCE_M = 0.05  # every link above the hand's keeps this far above the board (m)
DIP_M = 0.02  # a move's hand dips at most this far under the lower of its ends (m)
# How far (m) a point of the arm, or of what it holds, can lie from each joint's axis, joints 1
# to 7, from the Panda's lengths (Franka's DH parameters: 0.333, 0.316, 0.0825, 0.384, 0.088,
# the flange 0.107; the fingertips 0.103 beyond it, the hand 0.10 to either side of joint 7's
# axis) plus 0.1 for a held object's half length, rounded up: joint 1 to the fingertips at full
# stretch 1.17, joint 2 1.26, joint 3 0.95, joint 4 0.86, joints 5 and 6 0.5, joint 7 0.25. No
# point moves faster than the sum of each joint's speed times its lever.
JOINT_LEVER_M = np.array([1.3, 1.3, 1.1, 0.9, 0.55, 0.55, 0.3])


def urdf(visuals: bool = True) -> str:
    """The Panda URDF of ``pybullet_data`` (the arm, the hand and its meshes); without
    ``visuals``, a copy without its ``<visual>`` elements and with each collision mesh cut
    down to the corners of its convex hull (the same links, joints, inertias and collision
    shapes: Bullet collides with a mesh's convex hull; loading takes a third of the time,
    4 ms, and a tenth of the full URDF's: the visual meshes are 9 MB), for a world nobody
    renders and for the kinematics."""
    import pybullet_data

    path = f"{pybullet_data.getDataPath()}/franka_panda/panda.urdf"
    return path if visuals else _without_visuals(path)


@functools.cache
def _without_visuals(path: str) -> str:
    folder = Path(tempfile.mkdtemp(prefix="pointing-panda-"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    text = re.sub(r"<visual>.*?</visual>", "", Path(path).read_text(), flags=re.DOTALL)
    meshes = Path(path).parent / "meshes"
    names = sorted(set(re.findall(r'package://meshes/(collision/[^"]+\.obj)', text)))
    for name, hull in zip(names, hull_corners_obj([meshes / name for name in names]), strict=True):
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(hull)
        text = text.replace(f"package://meshes/{name}", str(folder / name))
    stripped = folder / "panda.urdf"
    stripped.write_text(text.replace("package://meshes/", f"{meshes}/"))
    return str(stripped)


HULL_MATCH_M = 1e-4  # Bullet's hull corners lie within 2e-5 m of the mesh vertices they come from


def hull_corners_obj(meshes: Sequence[Path]) -> list[str]:
    """For each mesh, a Wavefront OBJ of the vertices at the corners of its convex hull (as
    Bullet finds them, to within ``HULL_MATCH_M``), each written exactly as the mesh gives it,
    in a fan of triangles that names every one: Bullet collides with the convex hull of an
    OBJ's vertices, and the faces do not matter. The mesh itself when a corner is not near
    one of its vertices."""
    import pybullet

    out = []
    client = connect()
    cid = client._client
    try:
        for mesh in meshes:
            original = mesh.read_text()
            rows = [line.split()[1:4] for line in original.splitlines() if line.startswith("v ")]
            vertices = np.array(rows, dtype=np.float64)
            shape = pybullet.createCollisionShape(pybullet.GEOM_MESH, vertices=vertices.tolist(), physicsClientId=cid)
            body = pybullet.createMultiBody(0.0, shape, physicsClientId=cid)
            corners = np.array(pybullet.getMeshData(body, -1, physicsClientId=cid)[1])
            squared = (corners**2).sum(axis=1)[:, None] + (vertices**2).sum(axis=1)[None, :] - 2 * corners @ vertices.T
            near = squared <= HULL_MATCH_M**2
            if len(corners) < 4 or not near.any(axis=1).all():
                out.append(original)
                continue
            kept = dict.fromkeys(" ".join(rows[i]) for i in np.flatnonzero(near.any(axis=0)))  # near-copies too
            lines = [f"v {row}" for row in kept] + [f"f 1 {i} {i + 1}" for i in range(2, len(kept))]
            out.append("\n".join(lines) + "\n")
    finally:
        release(client)
    return out


ROOT_LINK = "panda_link0"  # the URDF's root: the robot's base


def urdf_text() -> str:
    """The Panda URDF with its meshes named by absolute ``file://`` paths (the URDF names them
    ``package://meshes/...``, a ROS package nobody has), as RViz and robot_state_publisher
    read it from ``robot_description``."""
    path = Path(urdf())
    return path.read_text().replace("package://meshes/", f"file://{path.parent}/meshes/")


_IDLE: list[Any] = []  # physics clients given back (release), emptied: the next worlds' (connecting takes 16 ms)
_IDLE_LOCK = threading.Lock()
MAX_IDLE = 4


def connect() -> Any:
    """A pybullet physics client of its own, without a window (a ``BulletClient``): an empty
    one given back by :func:`release` when there is one, else a new one."""
    with _IDLE_LOCK:
        if _IDLE:
            return _IDLE.pop()
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    class Client(BulletClient):
        """A ``BulletClient`` that binds each pybullet function to its client once (the stock
        one makes a new partial on every call: a tenth of the simulated robot's own time);
        ``disconnect`` unbinds them all, as the stock one sets its client to none."""

        def __getattr__(self, name: str) -> Any:
            attribute = super().__getattr__(name)
            if name == "disconnect":
                for bound in [k for k, v in vars(self).items() if isinstance(v, functools.partial)]:
                    del self.__dict__[bound]
            elif isinstance(attribute, functools.partial):
                self.__dict__[name] = attribute
            return attribute

    return Client(connection_mode=pybullet.DIRECT)


def release(p: Any) -> None:
    """Give back a client from :func:`connect` that its world is done with: emptied
    (``resetSimulation``: no body, constraint or setting of that world is left), for the next
    world to use; disconnected when enough are idle."""
    p.resetSimulation()
    with _IDLE_LOCK:
        if len(_IDLE) < MAX_IDLE:
            _IDLE.append(p)
            return
    p.disconnect()


@atexit.register  # before the interpreter takes pybullet apart
def _close_idle() -> None:
    with _IDLE_LOCK:
        while _IDLE:
            _IDLE.pop().disconnect()


def top_down(p: Any, yaw: float) -> Sequence[float]:
    """The hand pointing down, its fingers closing across an object whose length lies along
    ``yaw`` (rad, about the workplane's z; a quaternion)."""
    return tuple(p.getQuaternionFromEuler([math.pi, 0.0, yaw]))


class PandaKinematics:
    """Inverse and forward kinematics of a Panda standing at ``base_position`` with
    ``base_orientation`` (a quaternion) in the world (workplane) frame. :meth:`shared` gives
    one per mount and thread (loading the URDF is most of a simulated session's start)."""

    def __init__(self, base_position: Sequence[float], base_orientation: Sequence[float],
                 damping: tuple[float, float] = (IK_DAMPING_FIRST, IK_DAMPING)) -> None:  # fmt: skip
        """``damping``: the IK's, its first round's and the rounds' after it (see :data:`IK_DAMPING`)."""
        import pybullet

        self.p = connect()
        self.body = self.p.loadURDF(urdf(visuals=False), base_position, base_orientation, useFixedBase=True)
        cid = self.p._client  # the hot calls straight to pybullet (a BulletClient looks each name up per call)
        self._reset = functools.partial(pybullet.resetJointStatesMultiDof, self.body, list(range(ARM_JOINTS)),
                                        physicsClientId=cid)  # fmt: skip
        self._link = functools.partial(pybullet.getLinkState, self.body, physicsClientId=cid)
        self._links = functools.partial(pybullet.getLinkStates, self.body, physicsClientId=cid)
        joints = range(self.p.getNumJoints(self.body))
        moving = sum(self.p.getJointInfo(self.body, j)[2] != self.p.JOINT_FIXED for j in joints)  # the fingers too
        self._first, self._damping = [damping[0]] * moving, [damping[1]] * moving

    @staticmethod
    def shared(base_position: Sequence[float], base_orientation: Sequence[float]) -> PandaKinematics:
        key = (threading.get_ident(), *(round(float(v), 9) for v in (*base_position, *base_orientation)))
        if key not in _SHARED:
            if not _SHARED:
                atexit.register(_close_shared)  # before the interpreter takes pybullet apart
            _SHARED[key] = PandaKinematics(base_position, base_orientation)
        return _SHARED[key]

    def close(self) -> None:
        self.p.disconnect()

    def forward(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """The hand's position (m, world frame) at joint angles ``q``."""
        self._reset([[float(a)] for a in q[:ARM_JOINTS]])
        return np.array(self._link(HAND_LINK, computeForwardKinematics=True)[4])

    def inverse(self, position: Sequence[float], orientation: Sequence[float],
                seed: NDArray[np.float64] = READY) -> NDArray[np.float64] | None:  # fmt: skip
        """Joint angles that put the hand at ``position`` with ``orientation``, within the
        joint limits; None when the Panda cannot reach it. pybullet's solver is local: it
        starts from ``seed``, then from the ready pose, then from fixed spread-out poses,
        and the first solution found is taken (the one nearest the arm's own pose first)."""
        return next(self.solutions(position, orientation, seed), None)

    def solutions(self, position: Sequence[float], orientation: Sequence[float],
                  seed: NDArray[np.float64] = READY) -> Iterator[NDArray[np.float64]]:  # fmt: skip
        """The solutions :meth:`inverse` would take, in its order (from each start that gives one)."""
        target = np.asarray(position, dtype=np.float64)
        for start in (np.asarray(seed, dtype=np.float64), READY, *SEEDS):
            q = self._solve(target, orientation, start)
            if q is not None:
                yield q

    def along(self, q: NDArray[np.float64], positions: Sequence[Sequence[float]],
              orientation: Sequence[float]) -> NDArray[np.float64] | None:  # fmt: skip
        """From joint angles ``q``, the hand moved through ``positions`` in turn (a straight
        approach or retreat, a few cm per step): the joint angles at the last, each step
        near the one before (no joint turns more than half a radian); None when it cannot."""
        for position in positions:
            nxt = self._solve(np.asarray(position, dtype=np.float64), orientation, q)
            if nxt is None or float(np.max(np.abs(nxt - q))) > 0.5:
                return None
            q = nxt
        return q

    def clear(self, start: NDArray[np.float64], goal: NDArray[np.float64], samples: int = 12) -> bool:
        """Whether the straight joint-space move keeps the hand from dipping more than
        ``DIP_M`` under the lower of its two ends and every other link ``CLEARANCE_M / 2``
        above the board (checked at ``samples`` points along it)."""
        floor = min(self.forward(start)[2], self.forward(goal)[2]) - DIP_M
        for s in np.linspace(0.0, 1.0, samples):
            hand = self.forward(start + s * (goal - start))
            if hand[2] < max(floor, 0.0) or self._lowest_link() < CLEARANCE_M / 2:
                return False
        return True

    def _solve(self, target: NDArray[np.float64], orientation: Sequence[float],
               start: NDArray[np.float64]) -> NDArray[np.float64] | None:  # fmt: skip
        q = start
        self.forward(q)  # pybullet's IK starts where the arm stands, and improves on its own answer (IK_DAMPING)
        for damping in (self._first, self._damping, self._damping, self._damping):
            solved = self.p.calculateInverseKinematics(self.body, HAND_LINK, target.tolist(), list(orientation),
                                                       maxNumIterations=100, residualThreshold=1e-6,
                                                       jointDamping=damping)  # fmt: skip
            q = np.clip(np.array(solved[:ARM_JOINTS]), LOWER, UPPER)
            miss = float(np.linalg.norm(self.forward(q) - target))
            if miss <= REACH_TOLERANCE_M / 5:
                break
        if miss > REACH_TOLERANCE_M:
            return None
        hand = self._link(HAND_LINK, computeForwardKinematics=True)[5]
        if abs(float(np.dot(hand, orientation))) < math.cos(math.radians(5) / 2):  # more than 5 degrees off
            return None
        if self._lowest_link() < CLEARANCE_M:
            return None  # an elbow or wrist down at the board: not a pose to move through
        return q

    def _lowest_link(self) -> float:
        """The height of the lowest of links 2 to 7 (m) at the pose :meth:`forward` set last."""
        return min(s[4][2] for s in self._links(list(range(1, ARM_JOINTS))))


_SHARED: dict[tuple[float, ...], PandaKinematics] = {}


def _close_shared() -> None:
    while _SHARED:
        _SHARED.popitem()[1].close()


@dataclass(frozen=True)
class Trajectory:
    """A straight joint-space move from ``start`` to ``goal``: every joint follows one
    trapezoidal profile s(t) in 0..1, its peak path speed and acceleration the largest that
    keep each joint within ``velocity`` and ``acceleration`` (rad/s, rad/s^2)."""

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    speed: float  # path units (0..1) per second at cruise
    accel: float  # path units per second^2

    @classmethod
    def plan(cls, start: NDArray[np.float64], goal: NDArray[np.float64], velocity: NDArray[np.float64],
             acceleration: NDArray[np.float64]) -> Trajectory:  # fmt: skip
        delta = np.abs(np.asarray(goal) - np.asarray(start))
        if not np.any(delta > 1e-9):
            return cls(np.asarray(start, float), np.asarray(goal, float), math.inf, math.inf)
        moving = delta > 1e-9
        speed = float(np.min(velocity[moving] / delta[moving]))
        accel = float(np.min(acceleration[moving] / delta[moving]))
        return cls(np.asarray(start, float), np.asarray(goal, float), speed, accel)

    @functools.cached_property  # read at every step of the move
    def ramp_s(self) -> float:
        """Seconds to reach cruise speed (or the peak, on a short move)."""
        if math.isinf(self.speed):
            return 0.0
        return min(self.speed / self.accel, math.sqrt(1.0 / self.accel))

    @functools.cached_property
    def duration_s(self) -> float:
        if math.isinf(self.speed):
            return 0.0
        ramp = self.ramp_s
        peak = self.accel * ramp
        return 2 * ramp + max(0.0, 1.0 - peak * ramp) / peak

    def path(self, t: float) -> tuple[float, float]:
        """s(t) and ds/dt."""
        total = self.duration_s
        if t <= 0 or total == 0:
            return (0.0, 0.0) if total > 0 else (1.0, 0.0)
        if t >= total:
            return 1.0, 0.0
        ramp, a = self.ramp_s, self.accel
        peak = a * ramp
        if t < ramp:
            return 0.5 * a * t * t, a * t
        if t > total - ramp:
            left = total - t
            return 1.0 - 0.5 * a * left * left, a * left
        return 0.5 * a * ramp * ramp + peak * (t - ramp), peak

    def at(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joint angles and velocities at ``t`` seconds into the move."""
        s, ds = self.path(t)
        delta = self.goal - self.start
        return self.start + s * delta, ds * delta


@dataclass
class Motion:
    """A trajectory being followed, which a stop brings to rest along its path: the path
    speed falls at ``stop_accel`` (path units per s^2; by default the trajectory's own
    acceleration, so each joint within the limits it was planned with) and the arm then
    holds where it came to rest."""

    trajectory: Trajectory
    started_at: float
    stop_accel: float = 0.0  # 0: the trajectory's
    stopped_at: float | None = None
    _stop_s: float = 0.0
    _stop_speed: float = 0.0

    def stop(self, now: float) -> None:
        if self.stopped_at is None:
            self.stopped_at = now
            self._stop_s, self._stop_speed = self.trajectory.path(now - self.started_at)

    def path(self, now: float) -> tuple[float, float]:
        if self.stopped_at is None:
            return self.trajectory.path(now - self.started_at)
        t = now - self.stopped_at
        a, v0 = self._decel, self._stop_speed
        t = min(t, v0 / a if a > 0 else 0.0)
        return min(1.0, self._stop_s + v0 * t - 0.5 * a * t * t), max(0.0, v0 - a * t)

    def at(self, now: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        s, ds = self.path(now)
        delta = self.trajectory.goal - self.trajectory.start
        return self.trajectory.start + s * delta, ds * delta

    @property
    def _decel(self) -> float:
        return self.stop_accel if self.stop_accel > 0 else self.trajectory.accel

    def rest(self) -> NDArray[np.float64]:
        """The joint angles where this motion ends: its goal, or where its stop brings it to rest."""
        return self.trajectory.goal if self.stopped_at is None else self.at(self.ends_at())[0]

    def done(self, now: float) -> bool:
        if self.stopped_at is not None:  # by the time it comes to rest: its speed, computed, may stay a hair above 0
            return now + 1e-9 >= self.ends_at()
        return now - self.started_at >= self.trajectory.duration_s

    def ends_at(self) -> float:
        """When the motion is over (:meth:`done` from then on; s, the clock's)."""
        if self.stopped_at is not None:
            a, v0 = self._decel, self._stop_speed
            return self.stopped_at + (v0 / a if a > 0 else 0.0)
        return self.started_at + self.trajectory.duration_s

    @functools.cached_property
    def _lever_m(self) -> float:
        """How far (m) a point of the arm moves at most per unit of the path: each joint's
        travel times its lever (:data:`JOINT_LEVER_M`). 0 for a move of no length."""
        if math.isinf(self.trajectory.speed):  # nowhere to go (Trajectory.plan)
            return 0.0
        return float(np.dot(JOINT_LEVER_M, np.abs(self.trajectory.goal - self.trajectory.start)))

    @functools.cached_property
    def top_accel_m_s2(self) -> float:
        """A bound on how hard any point of the arm accelerates during this motion (m/s^2): the
        path's acceleration (a stop's deceleration included) through each joint's lever, plus
        the turning of every joint at the path's top speed."""
        if self._lever_m == 0.0:
            return 0.0
        speed = self.trajectory.speed
        travel = float(np.sum(np.abs(self.trajectory.goal - self.trajectory.start)))
        return self._lever_m * (max(self._decel, self.trajectory.accel) + speed * speed * travel)

    def reach_s(self, now: float, distance_m: float) -> float:
        """How long from ``now`` (s) no point of the arm can have moved ``distance_m``: each
        joint's speed times its lever (:data:`JOINT_LEVER_M`) bounds a point's speed, and the
        path's speed grows at most at the trajectory's acceleration (a stop only slows it)."""
        if self._lever_m == 0.0:
            return math.inf  # no point moves
        v0 = self.path(now)[1] * self._lever_m
        a = 0.0 if self.stopped_at is not None else self.trajectory.accel * self._lever_m
        if a == 0.0:
            return distance_m / v0 if v0 > 0 else math.inf
        return (math.sqrt(v0 * v0 + 2 * a * distance_m) - v0) / a
