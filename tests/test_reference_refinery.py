"""The benchmark's baseline is the reference's per-frame path, faults included."""

import dataclasses

import numpy as np

from app.bench.reference_refinery import ReferenceRefinery
from app.sim.operator import skeleton
from modalities.keypoints import layout


def frame(cell, camera, aim):
    joints = skeleton(cell.operator, {"right": aim})
    return camera.keypoints(joints, layout("openpose18")), camera.render_depth(joints)


def test_it_publishes_the_mean_of_five_in_the_camera_frame(cell, camera, true_workplane):
    ref = ReferenceRefinery(true_workplane, cell.camera.intrinsics)
    pose, depth = frame(cell, camera, (0.30, 0.30))
    for i in range(4):
        assert ref.process(i / 30, [pose], depth)["right"] is None  # the buffer is not full yet
    p = ref.process(4 / 30, [pose], depth)["right"]
    xy = true_workplane.workplane_from_camera(p)[:2]
    assert np.hypot(xy[0] - 0.30, xy[1] - 0.30) < 0.01


def test_its_faults_are_there(cell, camera, true_workplane):
    ref = ReferenceRefinery(true_workplane, cell.camera.intrinsics)
    joints = skeleton(cell.operator, {"right": (0.30, 0.30)})
    bystander = skeleton(dataclasses.replace(cell.operator, position=(0.80, 0.95)), {"right": (0.60, 0.20)})
    depth = camera.render_depth({**joints, **{f"b_{k}": v for k, v in bystander.items()}})
    pose, other = (camera.keypoints(j, layout("openpose18")) for j in (joints, bystander))
    for i in range(5):
        clean = ref.process(i / 30, [pose], depth)["right"]
    mixed = ref.process(5 / 30, [pose, other], depth)["right"]  # a second person, the same buffer
    moved = true_workplane.workplane_from_camera(mixed)[:2] - true_workplane.workplane_from_camera(clean)[:2]
    assert np.hypot(*moved) > 0.03  # the other person's hit pulled the operator's mean away
    rest_joints = skeleton(cell.operator, {})
    rest = camera.keypoints(rest_joints, layout("openpose18"))
    rest_depth = camera.render_depth(rest_joints)
    stale = [ref.process(1 + i / 30, [rest], rest_depth)["right"] for i in range(12)]
    assert all(p is not None for p in stale[:10]) and stale[10] is None  # a stale mean for 10 misses
