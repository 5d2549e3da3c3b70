"""The simulated Panda behind the robot port (app/sim/robot.py): physics decides what the
robot holds and where objects lie, polled tick by tick as the decision layer polls it."""

import numpy as np
import pytest

from app.cell import WorldObject
from app.sim import panda
from app.sim.robot import TAKE_S, Faults, SimulatedRobot
from app.sim.world import World
from skills.clock import ManualClock
from skills.robot import RobotFailure, SkillStatus
from skills.snap.goal import SnapResult, TargetType

TICK_S = 0.1


def rig(cell, objects=None, glide=True):
    clock = ManualClock()
    world = World(cell.objects if objects is None else objects, cell.areas)
    return clock, world, SimulatedRobot(world, clock, cell, glide=glide)


def poll_for(clock, robot, ticks):
    """The robot polled every tick for ``ticks`` ticks; the last poll's status."""
    status = None
    for _ in range(ticks):
        clock.advance(TICK_S)
        status = robot.poll()
    return status


def target(oid, xy, cls="big_bolt"):
    """A selection of object ``oid`` (as a snap server answers) at board point ``xy``."""
    return SnapResult(oid, TargetType.OBJECT, cls, (xy[0], xy[1], 0.0), False, 1.0, "test")


def ticks_until_done(clock, robot, limit_s=30.0):
    """Poll every tick until the skill ends; every poll before the last says RUNNING."""
    ticks = 0
    while True:
        clock.advance(TICK_S)
        ticks += 1
        status = robot.poll()
        if status is not SkillStatus.RUNNING:
            return status, ticks * TICK_S
        assert robot.state.busy
        assert ticks * TICK_S < limit_s, "the skill never ended"


def test_pick_place_and_give_move_the_objects_as_physics_leaves_them(cell):
    clock, world, robot = rig(cell)
    robot.pick(target("bb1", world.objects["bb1"].xy))
    assert robot.state.busy and robot.state.skill == "pick"
    status, took = ticks_until_done(clock, robot)
    assert status is SkillStatus.SUCCEEDED and took > 1.0  # the arm moved there: no teleport
    assert robot.state.holding == "bb1" and robot.state.holding_class == "big_bolt"
    assert world.objects["bb1"].state == "held"
    assert robot.physics.position("bb1")[2] > 0.05  # lifted off the board, in the fingers
    robot.place((0.12, 0.45, 0.0), "right_area")
    status, _ = ticks_until_done(clock, robot)
    assert status is SkillStatus.SUCCEEDED and robot.state.holding is None
    assert world.area_of("bb1") == "right_area"
    assert np.hypot(*np.subtract(world.objects["bb1"].xy, (0.12, 0.45))) < 0.01  # where it was put
    assert robot.physics.position("bb1")[2] == pytest.approx(cell.classes["big_bolt"].size_m[2] / 2, abs=0.003)
    robot.give(target("sd1", world.objects["sd1"].xy, "screwdriver"))  # fetch and hand over
    status, _ = ticks_until_done(clock, robot)
    assert status is SkillStatus.SUCCEEDED and world.objects["sd1"].state == "given"
    assert "sd1" not in robot.physics.bodies and robot.state.holding is None
    assert [(h["skill"], h["target"], h["ok"], h["reason"]) for h in robot.history] == [
        ("pick", "bb1", True, None), ("place", "bb1", True, None), ("give", "sd1", True, None)
    ]  # fmt: skip


def test_a_neighbour_3_cm_away_stays_where_it_lies_through_a_pick_and_a_place(cell):
    width = cell.classes["big_bolt"].size_m[1]
    gap = 0.03  # between the two bolts, across the fingers: the side the fingers open to
    objects = [WorldObject("bb1", "big_bolt", (0.40, 0.30)), WorldObject("bb2", "big_bolt", (0.40, 0.30 + width + gap))]
    clock, _, robot = rig(cell, objects)
    before = robot.physics.position("bb2")
    robot.pick(target("bb1", (0.40, 0.30)))
    assert ticks_until_done(clock, robot)[0] is SkillStatus.SUCCEEDED
    robot.place((0.25, 0.45, 0.0))
    assert ticks_until_done(clock, robot)[0] is SkillStatus.SUCCEEDED
    assert np.linalg.norm(robot.physics.position("bb2") - before) <= 0.005
    assert all(h["knocked"] == [] for h in robot.history)


def test_a_neighbour_too_close_to_grip_between_is_knocked_and_that_is_said(cell):
    width = cell.classes["big_bolt"].size_m[1]
    objects = [
        WorldObject("bb1", "big_bolt", (0.40, 0.30)),
        WorldObject("bb2", "big_bolt", (0.40, 0.30 + width + 0.002)),
    ]
    clock, world, robot = rig(cell, objects)
    robot.pick(target("bb1", (0.40, 0.30)))  # a finger comes down on bb2, 2 mm beside it
    ticks_until_done(clock, robot)
    assert robot.history[-1]["knocked"] == ["bb2"]
    assert world.objects["bb2"].xy != pytest.approx((0.40, 0.30 + width + 0.002), abs=0.005)  # the world follows


def test_a_target_out_of_reach_is_refused_before_anything_moves(cell):
    clock, _, robot = rig(cell)
    corner = (0.05, 0.58)  # the board's far corner: 0.83 m from the base
    joints, hand = robot.physics.joints(), robot.physics.hand()
    robot.pick(target("ghost", corner))
    assert robot.poll() is SkillStatus.FAILED and robot.failure is RobotFailure.UNREACHABLE
    assert robot.history[-1]["reason"] == RobotFailure.UNREACHABLE.value
    poll_for(clock, robot, 10)
    assert np.allclose(robot.physics.joints(), joints, atol=1e-4) and np.allclose(robot.physics.hand(), hand, atol=1e-4)


def test_every_point_of_the_board_well_within_the_pandas_reach_is_planned_for(cell):
    """The Panda reaches 0.855 m; a top-down grasp on the board 0.3 to 0.7 m from its base,
    from the ready pose, is planned (the skill runs), wherever on the board it lies."""
    rng = np.random.default_rng(7)
    base = np.array(cell.robot.base_from_workplane.inverse().translation[:2])
    width, depth = cell.board.size
    tried = 0
    while tried < 30:
        xy = (float(rng.uniform(0, width)), float(rng.uniform(0, depth)))
        if not 0.3 <= float(np.hypot(*(np.asarray(xy) - base))) <= 0.7:
            continue
        tried += 1
        _, _, robot = rig(cell, objects=[])
        robot.pick(target("ghost", xy))
        status = robot.poll()
        assert status is SkillStatus.RUNNING, (xy, robot.failure)
        robot.close()


def test_a_stop_mid_trajectory_brings_the_arm_to_rest_and_it_stays_there(cell):
    clock, world, robot = rig(cell)
    robot.pick(target("bb4", world.objects["bb4"].xy))
    for _ in range(8):  # under way
        clock.advance(TICK_S)
        assert robot.poll() is SkillStatus.RUNNING
    moving_from = robot.physics.hand()
    robot.stop()
    assert robot.poll() is SkillStatus.FAILED and robot.failure is RobotFailure.ABORTED
    assert not robot.state.busy  # the skill ended at once; the arm decelerates
    poll_for(clock, robot, 10)
    rest = robot.physics.hand()
    assert len(robot.stops) == 1 and 0.0 < robot.stops[0] < 0.08  # it travelled a little after the stop
    assert np.linalg.norm(rest - moving_from) < 0.08
    for _ in range(30):  # it holds: nothing resumes by itself
        clock.advance(TICK_S)
        assert robot.poll() is SkillStatus.FAILED
    assert np.linalg.norm(robot.physics.hand() - rest) < 0.001
    assert world.objects["bb4"].state == "table" and robot.state.holding is None


def test_a_grasp_that_slips_is_reported_and_the_robot_does_not_claim_to_hold(cell):
    clock, world, robot = rig(cell)
    robot.faults = Faults(grasp_fails={"bb2"})
    robot.pick(target("bb2", world.objects["bb2"].xy))
    status, _ = ticks_until_done(clock, robot)
    assert status is SkillStatus.FAILED and robot.failure in (RobotFailure.SLIPPED, RobotFailure.GRASP_FAILED)
    assert robot.state.holding is None and world.objects["bb2"].state == "table"
    assert robot.physics.position("bb2")[2] < 0.03  # back on the board
    robot.faults = Faults()
    robot.pick(target("bb3", world.objects["bb3"].xy))  # the next grasp holds
    assert ticks_until_done(clock, robot)[0] is SkillStatus.SUCCEEDED and robot.state.holding == "bb3"


@pytest.mark.parametrize("oid", ["sb1", "sb4", "bb1"])
def test_an_object_held_in_a_still_hand_rests_there_and_nothing_is_stepped(cell, oid):
    """The grasp joint holds the object up; Bullet's finger contacts against it rattled a
    small bolt in a still hand for as long as it was held (turning at up to 2 rad/s), and a
    world with an object not at rest is stepped every step."""
    clock, world, robot = rig(cell)
    cls = world.objects[oid].class_id
    robot.pick(target(oid, world.objects[oid].xy, cls))
    assert ticks_until_done(clock, robot)[0] is SkillStatus.SUCCEEDED and robot.state.holding == oid
    poll_for(clock, robot, 5)  # the rest check runs every 0.2 s
    assert robot.physics.still
    solved, at = robot.physics.solved, robot.physics.position(oid)
    for _ in range(30):
        clock.advance(TICK_S)
        assert robot.poll() is SkillStatus.SUCCEEDED and robot.state.holding == oid
    assert robot.physics.solved == solved  # nothing stepped for 3 s
    assert np.array_equal(robot.physics.position(oid), at)
    assert {"left", "right"} <= robot.physics.touching(oid)
    robot.place((0.12, 0.45, 0.0), "right_area")  # and it moves on with the hand when the arm does
    assert ticks_until_done(clock, robot)[0] is SkillStatus.SUCCEEDED and world.area_of(oid) == "right_area"


def test_a_handed_over_object_is_held_until_the_operator_takes_it(cell):
    clock, world, robot = rig(cell)
    robot.pick(target("bb2", world.objects["bb2"].xy))
    assert ticks_until_done(clock, robot)[0] is SkillStatus.SUCCEEDED
    robot.give()
    last = robot.physics.hand()
    while True:  # until the hand has come to rest at the hand-over pose
        clock.advance(TICK_S)
        assert robot.poll() is SkillStatus.RUNNING and world.objects["bb2"].state == "held"
        hand = robot.physics.hand()
        arrived = np.linalg.norm(hand - (0.4, 0.4, 0.3)) < 0.005 and np.linalg.norm(hand - last) < 0.001
        last = hand
        if arrived:
            break
    waited = 0.0
    while world.objects["bb2"].state == "held":
        clock.advance(TICK_S)
        waited += TICK_S
        robot.poll()
    assert waited == pytest.approx(TAKE_S, abs=2 * TICK_S + 1e-9)  # the operator took it after a moment
    assert world.objects["bb2"].state == "given" and robot.state.holding is None
    assert ticks_until_done(clock, robot)[0] is SkillStatus.SUCCEEDED


def test_typed_failures_without_motion(cell):
    clock, world, robot = rig(cell)
    robot.place((0.1, 0.1, 0.0))
    assert robot.poll() is SkillStatus.FAILED and robot.failure is RobotFailure.NOT_HOLDING
    robot.give()
    assert robot.poll() is SkillStatus.FAILED and robot.failure is RobotFailure.NOT_HOLDING
    robot.pick(target("ghost", (0.55, 0.45)))  # nothing lies there: the fingers close on air
    status, _ = ticks_until_done(clock, robot)
    assert status is SkillStatus.FAILED and robot.failure is RobotFailure.GRASP_FAILED
    robot.pick(target("bb1", world.objects["bb1"].xy))
    robot.pick(target("bb2", world.objects["bb2"].xy))  # while the first runs
    assert robot.failure is RobotFailure.BUSY and robot.state.skill == "pick"
    assert ticks_until_done(clock, robot)[0] is SkillStatus.SUCCEEDED
    robot.pick(target("bb2", world.objects["bb2"].xy))
    assert robot.poll() is SkillStatus.FAILED and robot.failure is RobotFailure.ALREADY_HOLDING


def test_trajectories_keep_every_joint_within_its_limits_and_a_stop_decelerates_within_them():
    rng = np.random.default_rng(4)
    dt = 1e-3
    for _ in range(20):
        start, goal = rng.uniform(panda.LOWER, panda.UPPER), rng.uniform(panda.LOWER, panda.UPPER)
        if rng.random() < 0.3:
            goal = start + rng.normal(0, 0.02, 7)  # a short move: a triangular profile
        v, a = panda.MAX_VELOCITY * 0.3, panda.MAX_ACCELERATION * 0.3
        trajectory = panda.Trajectory.plan(start, goal, v, a)
        times = np.arange(0.0, trajectory.duration_s + dt, dt)
        q = np.array([trajectory.at(t)[0] for t in times])
        assert np.allclose(q[0], start) and np.allclose(trajectory.at(trajectory.duration_s + 1)[0], goal)
        dq = np.diff(q, axis=0) / dt
        ddq = np.diff(dq, axis=0) / dt
        assert np.all(np.abs(dq) <= v * 1.001 + 1e-9)
        assert np.all(np.abs(ddq) <= a * 1.01 + 1e-6)
        assert np.any(np.abs(dq).max(axis=0) >= 0.98 * v) or np.any(
            np.abs(ddq).max(axis=0) >= 0.98 * a
        )  # no slower than it may
        motion = panda.Motion(trajectory, 0.0, trajectory.accel / 0.3)  # a stop decelerates at the full limits
        a = panda.MAX_ACCELERATION
        stop_at = trajectory.duration_s * rng.uniform(0.1, 0.9)
        motion.stop(stop_at)
        after = np.arange(stop_at, stop_at + trajectory.duration_s, dt)
        qs = np.array([motion.at(t)[0] for t in after])
        dqs = np.diff(qs, axis=0) / dt
        assert np.all(np.abs(np.diff(dqs, axis=0) / dt) <= a * 1.01 + 1e-6)  # decelerating within the limits
        assert np.allclose(qs[-1], motion.rest()) and np.allclose(motion.at(after[-1] + 5)[0], motion.rest())
        assert motion.done(after[-1])


@pytest.mark.parametrize(("cls", "at", "off_mm"), [("small_bolt", (0.25, 0.18), (-2, -1, 0, 1, 2)),
                                                   ("screwdriver", (0.40, 0.07), (-3, -1.5, 0, 1.5, 3))])  # fmt: skip
def test_an_object_lying_a_few_mm_off_where_the_robot_aims_is_picked_put_down_and_let_go_of(cell, cls, at, off_mm):
    """A localisation error of a few mm: the fingers close on the object off its centre, and
    the place still lets go of it on the board where it was put (a 4 cm bolt let go of with
    the fingers 3.4 cm apart used to turn, wedge itself across them and go up with the hand,
    and one pressed into a finger's friction anchor hung there)."""
    failed = []
    for dx in off_mm:
        for dy in off_mm:
            clock, world, robot = rig(cell, [WorldObject("o1", cls, (at[0] + dx / 1000, at[1] + dy / 1000))])
            robot.pick(target("o1", at, cls))
            if ticks_until_done(clock, robot)[0] is not SkillStatus.SUCCEEDED:
                failed.append((dx, dy, "pick", robot.failure))
                continue
            robot.place((0.12, 0.45, 0.0))
            status, _ = ticks_until_done(clock, robot)
            if status is not SkillStatus.SUCCEEDED or world.objects["o1"].state != "table":
                failed.append((dx, dy, "place", robot.failure))
            elif np.hypot(*np.subtract(world.objects["o1"].xy, (0.12, 0.45))) > 0.01:
                failed.append((dx, dy, "put down elsewhere", world.objects["o1"].xy))
    assert failed == []


def test_an_arm_gliding_where_nothing_can_touch_it_ends_its_skills_as_when_every_step_is_solved(cell):
    """Gliding (nothing solved while the arm, and what it holds, moves 3 cm or more clear of
    everything else) changes no outcome: the same skills succeed, the objects lie within 2 mm
    of where solving every step leaves them, and a third of the arm's moving steps or more
    were glided over."""
    runs = []
    for glide in (False, True):
        clock, world, robot = rig(cell, glide=glide)
        robot.pick(target("bb1", world.objects["bb1"].xy))
        ticks_until_done(clock, robot)
        robot.place((0.12, 0.45, 0.0), "right_area")
        ticks_until_done(clock, robot)
        robot.give(target("sd1", world.objects["sd1"].xy, "screwdriver"))
        ticks_until_done(clock, robot)
        runs.append((robot, {oid: robot.physics.position(oid) for oid in robot.physics.bodies}))
    (solved, lying), (glided, lying_glided) = runs
    assert solved.glided_steps == 0 and glided.glided_steps > glided.moving_steps / 3
    assert [(h["skill"], h["target"], h["ok"], h["knocked"]) for h in glided.history] == [
        (h["skill"], h["target"], h["ok"], h["knocked"]) for h in solved.history
    ]
    assert lying.keys() == lying_glided.keys()
    for oid, p in lying.items():
        assert np.linalg.norm(lying_glided[oid] - p) < 0.002, oid


@pytest.mark.parametrize("ticks", [2, 5, 9, 13])
def test_a_stop_of_a_gliding_arm_brings_it_to_rest_where_a_solved_one_comes_to_rest(cell, ticks):
    hands = []
    for glide in (False, True):
        clock, world, robot = rig(cell, glide=glide)
        robot.pick(target("bb4", world.objects["bb4"].xy))
        poll_for(clock, robot, ticks)
        robot.stop()
        poll_for(clock, robot, 20)
        hands.append((robot.physics.hand(), robot.stops))
    (solved, solved_stops), (glided, glided_stops) = hands
    assert np.linalg.norm(glided - solved) < 0.001
    assert len(glided_stops) == len(solved_stops) and np.allclose(glided_stops, solved_stops, atol=0.001)


def test_no_point_of_the_arm_moves_farther_or_accelerates_harder_than_the_motions_bounds_say():
    """What gliding rests on (Motion.reach_s, Motion.top_accel_m_s2): within the time the
    first gives, the arm's lowest point (over every link's bounding box) moves less than the
    distance asked, and the fingertips accelerate less than the second says, on random moves
    between random poses, accelerating, cruising and stopped."""
    k = panda.PandaKinematics.shared([0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])
    rng = np.random.default_rng(7)
    shaped = [j for j in range(k.p.getNumJoints(k.body)) if k.p.getCollisionShapeData(k.body, j)]

    def lowest(q):
        k.forward(q)
        return min(k.p.getAABB(k.body, j)[0][2] for j in shaped)

    checked = 0
    for _ in range(12):
        start, goal = rng.uniform(panda.LOWER, panda.UPPER), rng.uniform(panda.LOWER, panda.UPPER)
        motion = panda.Motion(panda.Trajectory.plan(start, goal, panda.MAX_VELOCITY, panda.MAX_ACCELERATION), 0.0)
        if rng.random() < 0.5:
            motion.stop(rng.uniform(0.0, motion.ends_at()))
        for now in rng.uniform(0.0, motion.ends_at(), size=4):
            distance = float(rng.choice([0.01, 0.05, 0.2]))
            h = min(motion.reach_s(now, distance), motion.ends_at() - now)
            z0 = lowest(motion.at(now)[0])
            for t in np.linspace(now, now + h, 9)[1:]:
                assert abs(lowest(motion.at(t)[0]) - z0) <= distance
                checked += 1
            e = 1e-3  # the fingertips' acceleration by central differences
            if e < now < motion.ends_at() - e:
                fingertips = [k.forward(motion.at(t)[0]) for t in (now - e, now, now + e)]
                accel = np.linalg.norm(fingertips[0] - 2 * fingertips[1] + fingertips[2]) / e**2
                assert accel <= motion.top_accel_m_s2
    assert checked == 12 * 4 * 8


def test_a_stopped_motion_is_done_once_it_has_come_to_rest_wherever_the_clock_lands():
    """Its speed, computed at the moment of rest, can stay a hair above zero (the clock a sum
    of 1/120 s steps): a stop that never ended kept the physics solving a still arm, and its
    travel was never recorded."""
    trajectory = panda.Trajectory.plan(panda.READY, panda.PARKED, panda.MAX_VELOCITY, panda.MAX_ACCELERATION)
    for stop_at in np.linspace(0.05, trajectory.duration_s - 0.05, 97):
        motion = panda.Motion(trajectory, 0.0)
        motion.stop(float(stop_at))
        rest = motion.ends_at()
        assert not motion.done(rest - 1e-3)
        assert motion.done(rest) and motion.done(sum([1 / 120] * int(rest * 120 + 1)))
        assert motion.path(rest)[1] == pytest.approx(0.0, abs=1e-9)


def test_every_class_is_grasped_with_the_fingertips_clear_of_the_board(cell):
    """At the grasp height the fingertips stand off the board (at 8 mm they stood on it, and
    an arm a fraction of a millimetre lower pressed them in: their friction held the fingers
    open and a small bolt's grasp failed)."""
    from app.sim.robot import _grasp_z

    _, _, robot = rig(cell, [])
    p, k = robot.physics.p, robot.physics.kinematics
    for c in (c for c in cell.classes.values() if c.graspable):
        z = _grasp_z(c)
        q = k.inverse((0.40, 0.30, z), panda.top_down(k.p, 0.0))
        assert q is not None, c.id
        robot.physics.place_arm(q)
        for finger in panda.FINGER_JOINTS:
            p.resetJointState(robot.physics.arm, finger, panda.MAX_OPENING_M / 2)
            gap = min(x[8] for x in p.getClosestPoints(robot.physics.arm, robot.physics.board, 0.05, linkIndexA=finger))
            assert gap >= 0.0005, (c.id, finger, gap)


def test_the_panda_without_visuals_collides_with_the_same_shapes_as_pybullet_datas(tmp_path):
    """Its collision meshes are cut down to their hulls' corners (a third of the time to
    load): every link's collision shape, as Bullet builds it, is the one it builds from the
    URDF that pybullet_data ships, and the inertias are the same."""
    import re
    from pathlib import Path

    import pybullet

    full = Path(panda.urdf(visuals=True))
    plain = re.sub(r"<visual>.*?</visual>", "", full.read_text(), flags=re.DOTALL)
    reference = tmp_path / "reference.urdf"
    reference.write_text(plain.replace("package://meshes/", f"{full.parent}/meshes/"))
    client = pybullet.connect(pybullet.DIRECT)
    try:

        def shapes(path):
            body = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
            links = range(-1, pybullet.getNumJoints(body, physicsClientId=client))
            corners = [pybullet.getMeshData(body, j, physicsClientId=client)[1] for j in links]
            meshes = [np.array(sorted(map(tuple, np.round(c, 9)))) for c in corners]
            data = [pybullet.getCollisionShapeData(body, j, physicsClientId=client) for j in links]
            frames = [[(d[2], d[3], d[5], d[6]) for d in shapes] for shapes in data]  # all but the file's name
            inertia = [pybullet.getDynamicsInfo(body, j, physicsClientId=client)[:3] for j in links]
            return meshes, frames, inertia

        cut, cut_frames, cut_inertia = shapes(panda.urdf(visuals=False))
        ref, ref_frames, ref_inertia = shapes(reference)
    finally:
        pybullet.disconnect(client)
    assert sum(len(m) for m in ref) > 1000  # the hulls' corners: links with hundreds of them
    assert len(cut) == len(ref) and all(np.array_equal(a, b) for a, b in zip(cut, ref, strict=True))
    assert cut_frames == ref_frames and cut_inertia == ref_inertia

    def vertices(urdf):
        meshes = re.findall(r'filename="([^"]+[.]obj)"', Path(urdf).read_text())
        return sum(line.startswith("v ") for name in meshes for line in Path(name).read_text().splitlines())

    assert vertices(panda.urdf(visuals=False)) < vertices(reference) / 3  # what loading it costs


def test_a_mesh_is_cut_down_to_its_hulls_corners_and_one_without_a_hull_is_kept_as_it_is(tmp_path):
    """hull_corners_obj: a cube given with points inside it and a corner twice keeps its eight
    corners, each as the file writes it; a mesh that has no solid hull (a triangle) is kept."""
    import itertools

    corners = [f"{x} {y} {z}" for x, y, z in itertools.product(("-0.02", "0.02"), repeat=3)]
    inside = ["0.0 0.0 0.0", "0.01 -0.005 0.003"]
    cube = tmp_path / "cube.obj"
    cube.write_text("".join(f"v {v}\n" for v in [*inside, *corners, corners[3]]) + "f 1 2 3\n")
    triangle = tmp_path / "triangle.obj"
    triangle.write_text("# flat\nv 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0\nf 1 2 3\n")  # cut, it would lose a line
    cut, kept = panda.hull_corners_obj([cube, triangle])
    rows = [line[2:] for line in cut.splitlines() if line.startswith("v ")]
    assert sorted(rows) == sorted(corners)  # no inner point, no copy, written as given
    faces = [line.split()[1:] for line in cut.splitlines() if line.startswith("f ")]
    assert {int(i) for face in faces for i in face} == set(range(1, 9))  # every corner in a face
    assert kept == triangle.read_text()


def test_the_arms_clearance_follows_what_moves_under_it_an_object_added_and_one_taken_away(cell):
    from app.sim.physics import PhysicsCell

    physics = PhysicsCell(cell, [WorldObject("bb1", "big_bolt", (0.4, 0.3))])
    p, bolt = physics.p, physics.bodies["bb1"].uid
    links = [j for j in range(p.getNumJoints(physics.arm)) if p.getCollisionShapeData(physics.arm, j)]  # the base stays
    lowest_link = min(p.getAABB(physics.arm, j)[0][2] for j in links)
    assert physics.clearance() == pytest.approx(lowest_link - p.getAABB(bolt)[1][2], abs=1e-9)
    p.changeDynamics(bolt, -1, activationState=p.ACTIVATION_STATE_WAKE_UP)
    p.resetBaseVelocity(bolt, [0.0, 0.0, 1.0])  # tossed up
    physics.step(1 / 120, moving=True)
    assert physics.clearance() == 0.0  # something moves: nothing may glide
    physics.step(3.0, moving=True)
    bolt_top = p.getAABB(bolt)[1][2]
    assert 0.1 < physics.clearance() == pytest.approx(lowest_link - bolt_top, abs=1e-9)  # landed, at rest
    physics.add(WorldObject("sd1", "screwdriver", (0.5, 0.3)))
    sd_top = p.getAABB(physics.bodies["sd1"].uid)[1][2]
    assert physics.clearance() == pytest.approx(lowest_link - max(bolt_top, sd_top), abs=1e-9)
    physics.remove("bb1")
    physics.remove("sd1")
    assert physics.clearance() == pytest.approx(lowest_link, abs=1e-9)  # the board's surface
    physics.close()


def test_a_physics_client_binds_each_function_once_and_none_outlives_its_disconnect():
    import pybullet

    client = panda.connect()
    assert client.getNumBodies is client.getNumBodies and client.getNumBodies() == 0
    client.disconnect()
    other = panda.connect()  # may be given the id the first one had
    with pytest.raises(pybullet.error):
        client.getNumBodies()  # not the other's
    assert other.getNumBodies() == 0
    panda.release(other)


def test_a_world_at_rest_when_a_skill_ends_is_not_stepped_from_that_tick_on(cell):
    clock, world, robot = rig(cell)
    robot.pick(target("bb1", world.objects["bb1"].xy))
    status, _ = ticks_until_done(clock, robot)
    assert status is SkillStatus.SUCCEEDED and robot.physics.still  # the bolt held, the rest asleep: at once
    solved = robot.physics.solved
    assert poll_for(clock, robot, 5) is SkillStatus.SUCCEEDED and robot.physics.solved == solved


def test_the_ik_takes_the_arm_no_farther_than_pybullets_own_default_damped_solver(cell):
    """The IK finishes its solves lightly damped (fast), but starts as pybullet's default
    (0.5, pybullet's own when none is given) does: the solution near the arm's pose. Every
    object of the default world picked and put back where it lay, as ``bench robot`` does:
    each skill takes no longer than with pybullet's default-damped solver (the old IK)."""
    mount = cell.robot.base_from_workplane.inverse()
    pybullets = panda.PandaKinematics(mount.translation.tolist(), mount.quaternion_xyzw.tolist(), damping=(0.5, 0.5))
    took: dict[str, list[float]] = {}
    for name, kinematics in (("ours", None), ("pybullet's", pybullets)):
        clock, world, robot = rig(cell)
        if kinematics is not None:
            robot.physics.kinematics = kinematics
        took[name] = []
        for o in cell.objects:
            robot.pick(target(o.id, world.objects[o.id].xy, o.class_id))
            status, seconds = ticks_until_done(clock, robot)
            assert status is SkillStatus.SUCCEEDED, (name, o.id)
            robot.place((*o.at, 0.0))
            status, back = ticks_until_done(clock, robot)
            assert status is SkillStatus.SUCCEEDED, (name, o.id)
            took[name] += [seconds, back]
        robot.close()
    pybullets.close()
    assert all(a <= b + 0.15 for a, b in zip(took["ours"], took["pybullet's"], strict=True)), took
