import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.bench.reference_refinery import ReferenceRefinery
from app.sim.operator import skeleton
from modalities.geometry.depth import DepthImage
from modalities.keypoints import LAYOUTS, Pose2D, layout
from modalities.refinery import DropReason, GesturingRefinery, RayKind, RefineryParams

TARGETS = [(0.05, 0.05), (0.4, 0.3), (0.75, 0.55), (0.2, 0.5), (0.65, 0.1)]


@pytest.fixture(scope="module")
def table(camera):
    return camera.table_depth_m(np.float64)


def make(cell, workplane, **params):
    p = RefineryParams(**{**cell.gesture.__dict__, **params})
    return GesturingRefinery(workplane, cell.camera.intrinsics, p, cell.robot.base_from_workplane)


def frame(camera, table, joints, layout_name="openpose18", person_id=None, exact=False):
    depth = camera.render_depth(joints, table=table, exact=exact)
    return camera.keypoints(joints, layout(layout_name), person_id=person_id), depth


@pytest.mark.parametrize("layout_name", sorted(LAYOUTS))
@pytest.mark.parametrize("arm", ["right", "left"])
def test_exact_input_recovers_the_target_within_millimetres(cell, camera, table, true_workplane, layout_name, arm):
    refinery = make(cell, true_workplane)
    for k, target in enumerate(TARGETS):
        pose, depth = frame(camera, table, skeleton(cell.operator, {arm: target}), layout_name)
        for i in range(5):
            out = refinery.process(10.0 * k + i / 30, [pose], depth)
        point = out[0].points[arm]
        assert math.dist(point.xy, target) < 0.003, (target, point.xy)
        assert abs(point.p_workplane[2]) < 1e-9
        assert point.samples == 5
        assert np.allclose(point.p_camera, true_workplane.camera_from_workplane.apply([*point.p_workplane]))
        assert np.allclose(point.p_base, cell.robot.base_from_workplane.apply([*point.p_workplane]))


def test_the_resting_arm_is_dropped_not_guessed(cell, camera, table, true_workplane):
    refinery = make(cell, true_workplane)
    pose, depth = frame(camera, table, skeleton(cell.operator, {"right": (0.3, 0.3)}))
    out = refinery.process(0.0, [pose], depth)[0]
    assert out.arms["right"].dropped is None
    assert out.arms["left"].dropped is DropReason.OUTSIDE_WORKPLANE
    assert refinery.drops[DropReason.OUTSIDE_WORKPLANE] == 1 and refinery.hits == 1


def pointing_frame(cell, camera, table):
    return frame(camera, table, skeleton(cell.operator, {"right": (0.3, 0.3), "left": (0.5, 0.3)}))


def test_missing_keypoints_are_dropped(cell, camera, table, true_workplane):
    refinery = make(cell, true_workplane)
    pose, depth = pointing_frame(cell, camera, table)
    kp = pose.keypoints.copy()
    kp[4] = (-1, -1, 0.9)  # right wrist missing as OpenDR gives it (the reference used it)
    kp[7, 2] = 0.1  # left wrist below the confidence threshold
    out = refinery.process(0.0, [Pose2D(pose.layout, kp)], depth)[0]
    assert out.arms["right"].dropped is DropReason.MISSING_KEYPOINT
    assert out.arms["left"].dropped is DropReason.MISSING_KEYPOINT
    kp[[4, 7]] = np.nan
    out = refinery.process(0.1, [Pose2D(pose.layout, kp)], depth)[0]
    assert {a.dropped for a in out.arms.values()} == {DropReason.MISSING_KEYPOINT}


def test_zero_and_nan_depth_are_dropped(cell, camera, table, true_workplane):
    refinery = make(cell, true_workplane)
    pose, depth = pointing_frame(cell, camera, table)
    data = depth.data.copy()
    u, v = np.rint(pose.keypoints[2, :2]).astype(int)  # right shoulder
    data[v - 4 : v + 5, u - 4 : u + 5] = 0
    out = refinery.process(0.0, [pose], DepthImage(data, depth.scale_m))[0]
    assert out.arms["right"].dropped is DropReason.NO_DEPTH
    assert out.arms["left"].dropped is None
    metres = depth.data.astype(np.float32) * depth.scale_m
    u, v = np.rint(pose.keypoints[7, :2]).astype(int)  # left wrist
    metres[v - 4 : v + 5, u - 4 : u + 5] = np.nan
    out = refinery.process(0.1, [pose], DepthImage(metres, 1.0))[0]
    assert out.arms["left"].dropped is DropReason.NO_DEPTH
    assert out.arms["right"].dropped is None


def test_rays_parallel_to_or_away_from_the_plane(cell, camera, table, true_workplane):
    refinery = make(cell, true_workplane)
    body = cell.operator
    shoulder = skeleton(body)["right_shoulder"]
    level = skeleton(body)
    level["right_wrist"] = shoulder + np.array([0.0, -0.55, 0.0])  # horizontal, towards the camera
    level["right_elbow"] = shoulder + np.array([0.0, -0.3, 0.0])
    up = skeleton(body)
    up["right_wrist"] = shoulder + np.array([0.0, -0.5, 0.06])  # raised a little above level
    up["right_elbow"] = shoulder + np.array([0.0, -0.25, 0.03])
    for joints, reason in ((level, DropReason.PARALLEL_RAY), (up, DropReason.POINTING_AWAY)):
        pose, depth = frame(camera, table, joints, exact=True)
        # float depth at the exact joint depths: the ray is as built, to rounding
        out = refinery.process(0.0, [pose], depth)[0]
        assert out.arms["right"].dropped is reason


def test_a_too_short_ray_is_degenerate(cell, camera, table, true_workplane):
    refinery = make(cell, true_workplane)
    joints = skeleton(cell.operator, {"right": (0.3, 0.3)})
    direction = joints["right_wrist"] - joints["right_shoulder"]
    joints["right_wrist"] = joints["right_shoulder"] + 0.05 * direction / np.linalg.norm(direction)
    pose, depth = frame(camera, table, joints)
    assert refinery.process(0.0, [pose], depth)[0].arms["right"].dropped is DropReason.DEGENERATE_RAY


def test_running_mean_of_the_last_samples_and_staleness(cell, camera, table, true_workplane):
    # the arm jumps from A to B between two frames: without activation (which would drop that
    # transit) the buffer's mean is what this test is about
    refinery = make(cell, true_workplane, buffer_size=5, min_samples=3, stale_after_s=0.5, activation=False)
    a, depth_a = frame(camera, table, skeleton(cell.operator, {"right": (0.2, 0.2)}))
    b, depth_b = frame(camera, table, skeleton(cell.operator, {"right": (0.6, 0.4)}))
    t = 0.0
    for _ in range(2):
        out = refinery.process(t, [a], depth_a)[0]
        t += 0.03
    assert "right" not in out.points  # 2 < min_samples
    out = refinery.process(t, [a], depth_a)[0]
    assert math.dist(out.points["right"].xy, (0.2, 0.2)) < 0.003
    for _ in range(3):
        t += 0.03
        out = refinery.process(t, [b], depth_b)[0]
    # 2 of A and 3 of B in the buffer of 5
    expected = (2 * np.array((0.2, 0.2)) + 3 * np.array((0.6, 0.4))) / 5
    assert math.dist(out.points["right"].xy, expected) < 0.003
    assert out.points["right"].spread_m == pytest.approx(math.dist(expected, (0.2, 0.2)), abs=0.003)
    assert refinery.latest("right", t + 0.4) is not None
    assert refinery.latest("right", t + 0.6) is None  # stale
    out = refinery.process(t + 0.6, [a], depth_a)[0]
    assert "right" not in out.points  # the gap cleared the buffer: no stale mean survives


def test_each_person_has_their_own_buffers(cell, camera, table, true_workplane):
    import dataclasses

    refinery = make(cell, true_workplane)
    near = dataclasses.replace(cell.operator, position=(0.2, 0.8))
    far = dataclasses.replace(cell.operator, position=(0.62, 0.8))
    ja, jb = skeleton(near, {"right": (0.1, 0.2)}), skeleton(far, {"right": (0.7, 0.4)})
    depth = camera.render_depth({**ja}, table=camera.render_depth(jb, table=table).data * 0.001)
    poses = [camera.keypoints(ja, layout("openpose18")), camera.keypoints(jb, layout("openpose18"))]
    for i in range(6):
        out = refinery.process(i / 30, poses if i % 2 else poses[::-1], depth)
    by_target = {round(f.points["right"].xy[0], 1): f.person_id for f in out}
    assert set(by_target) == {0.1, 0.7}
    assert len(set(by_target.values())) == 2
    for f in out:
        assert f.points["right"].spread_m < 0.01  # never mixed with the other person's hits


def test_elbow_wrist_ray_is_selectable(cell, camera, table, true_workplane):
    refinery = make(cell, true_workplane, ray=RayKind.ELBOW_WRIST)
    pose, depth = frame(camera, table, skeleton(cell.operator, {"right": (0.3, 0.25)}))
    out = refinery.process(0.0, [pose], depth)[0]
    assert math.dist(out.arms["right"].hit_workplane[:2], (0.3, 0.25)) < 0.005  # a straight arm


def test_matches_the_reference_on_clean_frames(cell, camera, table, true_workplane):
    """Where none of the reference's faults bites (one person, no holes, every keypoint on a
    whole pixel, as the reference's OpenDR poses give them), the two compute the same point."""
    for k, target in enumerate(TARGETS):
        ours, base = make(cell, true_workplane), ReferenceRefinery(true_workplane, cell.camera.intrinsics)
        pose, depth = frame(camera, table, skeleton(cell.operator, {"right": target, "left": (0.4, 0.3)}))
        whole = pose.keypoints.copy()
        whole[:, :2] = np.floor(whole[:, :2])
        pose = Pose2D(pose.layout, whole, pose.person_id)
        for i in range(5):
            a = ours.process(k + i / 30, [pose], depth)[0]
            b = base.process(k + i / 30, [pose], depth)
        for arm in ("right", "left"):
            assert np.allclose(a.points[arm].p_camera, b[arm], atol=1e-3), (target, arm)


@st.composite
def garbage_frames(draw):
    values = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([-1.0, 0.0, 20.0])
    kp = draw(st.lists(st.tuples(values, values, values), min_size=18, max_size=18))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    data = rng.choice([0.0, np.nan, 0.5, 1.2, 3.0, 1e9, -1.0], size=(36, 64))
    if draw(st.booleans()):
        return Pose2D(layout("openpose18"), np.array(kp)), DepthImage(data, 1.0)
    data = np.nan_to_num(data * 1000, nan=0, posinf=0).clip(0, 65535).astype(np.uint16)
    return Pose2D(layout("openpose18"), np.array(kp)), DepthImage(data, 0.001)


@pytest.mark.slow
@given(garbage_frames())
@settings(max_examples=150, suppress_health_check=[HealthCheck.too_slow])
def test_garbage_never_raises(case):
    from modalities.geometry.intrinsics import CameraIntrinsics
    from modalities.workplane import Workplane

    pose, depth = case
    k = CameraIntrinsics(64, 36, 50, 50, 32, 18)
    board = np.array([[-0.3, 0.2, 1.5], [-0.3, -0.2, 2.0], [0.3, -0.2, 2.0], [0.3, 0.2, 1.5]])
    refinery = GesturingRefinery(Workplane.from_corners(board), k)
    for out in refinery.process(0.0, [pose], depth):
        for sample in out.arms.values():
            assert (sample.dropped is None) == (sample.hit_workplane is not None)
    assert refinery.hits + sum(refinery.drops.values()) == 2


def test_the_fast_observation_matches_keypoints_and_patches(cell, camera, true_workplane):
    joints = skeleton(cell.operator, {"right": (0.3, 0.3)})
    ray = {k: v for k, v in joints.items() if k.endswith(("shoulder", "elbow", "wrist"))}
    a = camera.table_image()
    pose, saved, _ = camera.observe(a, ray, layout("openpose18"))
    assert np.allclose(pose.keypoints, camera.keypoints(ray, layout("openpose18")).keypoints)
    full = camera.render_depth(joints)  # the full rendering agrees at the joints
    for u, v, _ in pose.keypoints[pose.keypoints[:, 2] > 0]:
        assert a.data[round(v), round(u)] == full.data[round(v), round(u)]
    refinery = make(cell, true_workplane)
    for i in range(5):
        out = refinery.process(i / 30, [pose], a)[0]
    assert math.dist(out.points["right"].xy, (0.3, 0.3)) < 0.003
    camera.restore(a, saved)
    assert np.array_equal(a.data, camera.table_image().data)


def test_a_person_whose_keypoints_a_frame_skips_is_painted_and_covers_who_stands_behind(cell, camera):
    lay = layout("openpose18")
    joints = skeleton(cell.operator, {"right": (0.3, 0.3)})
    ray = {k: v for k, v in joints.items() if k.endswith(("shoulder", "elbow", "wrist"))}
    to_camera, from_camera = camera.camera_from_workplane, camera.camera_from_workplane.inverse()
    nearer = {k: from_camera.apply(0.8 * to_camera.apply(np.asarray(v))) for k, v in ray.items()}  # same pixels
    observed_depth, painted_depth = camera.table_image(), camera.table_image()
    observed = camera.observe(observed_depth, nearer, lay, person_id=1)
    patches, projected = camera.paint(painted_depth, nearer, lay)
    assert np.array_equal(painted_depth.data, observed_depth.data) and projected == observed.joints
    assert not np.array_equal(painted_depth.data, camera.table_image().data)  # it is in the depth image
    operator = camera.observe(camera.table_image(), ray, lay, person_id=0)
    behind = camera.hide_occluded([(operator.pose, operator.joints)], occluders=[projected])[0]
    both = camera.hide_occluded([(operator.pose, operator.joints), (observed.pose, observed.joints)])[0]
    assert np.array_equal(behind.keypoints, both.keypoints)
    shown = operator.pose.keypoints[:, 2] > 0
    assert shown.sum() == 6 and np.all(behind.keypoints[shown, 2] == 0.05)  # every one covered: dropped
    camera.restore(painted_depth, patches)
    assert np.array_equal(painted_depth.data, camera.table_image().data)
    assert camera.paint(painted_depth, {"tail": ray["right_wrist"]}, lay) == ([], [])  # no joint of the layout
    assert projected == camera.projected(nearer, lay)  # the occluders as the other path gives them


# -- activation: only an arm that points gives samples ------------------------------------------
def _held(refinery, camera, table, joints, frames=6, t0=0.0):
    pose, depth = frame(camera, table, joints)
    return [refinery.process(t0 + i / 30, [pose], depth)[0] for i in range(frames)]


def test_a_ghost_wrist_on_the_pointing_arm_is_dropped_and_the_pointing_arm_kept(cell, camera, table, true_workplane):
    joints = skeleton(cell.operator, {"left": (0.45, 0.30)})
    joints["right_wrist"] = joints["left_wrist"].copy()  # the resting arm's wrist seen on the pointing one
    off = _held(make(cell, true_workplane, activation=False), camera, table, joints)[-1]
    assert set(off.points) == {"left", "right"}  # the paper's: the resting arm seems to point too
    assert math.dist(off.points["right"].xy, (0.45, 0.30)) > 0.05
    refinery = make(cell, true_workplane)
    on = _held(refinery, camera, table, joints)[-1]
    assert set(on.points) == {"left"} and math.dist(on.points["left"].xy, (0.45, 0.30)) < 0.005
    assert on.arms["right"].dropped is DropReason.GHOST
    assert refinery.drops[DropReason.GHOST] == 6


def test_a_bent_arm_does_not_point(cell, camera, table, true_workplane):
    joints = skeleton(cell.operator, {"right": (0.30, 0.30)})
    s = joints["right_shoulder"]
    down = np.array([0.0, 0.15, -1.0]) / np.hypot(0.15, 1.0)  # the elbow down by the body
    elbow = s + cell.operator.upper_arm * down  # the upper arm mostly down, the forearm to the board
    to_target = np.array([0.30, 0.05, 0.0]) - elbow
    wrist = elbow + cell.operator.forearm * to_target / np.linalg.norm(to_target)
    joints["right_elbow"], joints["right_wrist"] = elbow, wrist
    assert np.linalg.norm(wrist - s) / (cell.operator.upper_arm + cell.operator.forearm) < 0.85  # bent
    off = _held(make(cell, true_workplane, activation=False), camera, table, joints)[-1]
    assert "right" in off.points  # its ray meets the board
    out = _held(make(cell, true_workplane), camera, table, joints)[-1]
    assert out.arms["right"].dropped is DropReason.INACTIVE and "right" not in out.points


def test_a_wrist_in_transit_is_not_a_sample_and_one_held_again_is(cell, camera, table, true_workplane):
    refinery = make(cell, true_workplane)
    _held(refinery, camera, table, skeleton(cell.operator, {"right": (0.20, 0.20)}))
    moved = _held(refinery, camera, table, skeleton(cell.operator, {"right": (0.60, 0.40)}), frames=2, t0=0.2)
    assert moved[0].arms["right"].dropped is DropReason.INACTIVE  # 27 cm of wrist in 33 ms
    assert moved[1].arms["right"].dropped is None  # held: a sample again


def test_activation_is_a_cell_setting(tmp_path):
    from pathlib import Path

    from app.cell import CellConfig

    text = Path("config/cell.yaml").read_text().replace("  activation: true", "  activation: false")
    (tmp_path / "cell.yaml").write_text(text)
    assert CellConfig.load("config/cell.yaml").gesture.activation is True
    assert CellConfig.load(tmp_path / "cell.yaml").gesture.activation is False
