"""`python -m app bench refinery`: cost per frame of the gesturing refinery against the
reference's per-frame path (:class:`~app.bench.reference_refinery.ReferenceRefinery`, its
faults included), and what those faults cost in accuracy.

Timing: one person pointing with both arms, 1280 x 720 aligned depth, the default cell; the
two implementations run interleaved (ours, reference, ours, ...) on the same frames, for
``repeats`` rounds each; the figure is the median round's CPU time per frame. Accuracy: 300
frames of the operator pointing at a spot with the right arm under each condition a cell
meets (clean; holes in the depth at the wrist; the wrist keypoint missing as (-1, -1); a
bystander pointing elsewhere; the arm lowered after the gesture), counting the frames whose
published point (ours: the gesture point the frame hands to the snap inputs) is more than
3 cm from where the arm points, or published at all after the arm came down.
"""

from __future__ import annotations

import dataclasses
import statistics
import time
from typing import Any

import numpy as np

from app.bench.reference_refinery import ReferenceRefinery
from app.cell import CellConfig
from app.sim.camera import SimulatedCamera
from app.sim.operator import skeleton
from modalities.geometry.depth import DepthImage
from modalities.keypoints import Pose2D, layout
from modalities.refinery import GesturingRefinery
from modalities.workplane import Workplane

FPS = 30.0
WRONG_M = 0.03
CONDITIONS = ("clean", "depth_holes", "missing_wrist", "bystander", "arm_lowered")


def run(cell: CellConfig, frames: int = 3000, repeats: int = 5, accuracy_frames: int = 300) -> dict[str, Any]:
    camera = SimulatedCamera(cell.camera.intrinsics, cell.camera.camera_from_workplane, cell.camera.depth_scale_m)
    workplane = Workplane.from_corners(cell.camera.camera_from_workplane.apply(cell.board.corners_workplane))
    joints = skeleton(cell.operator, {"right": (0.30, 0.30), "left": (0.50, 0.25)})
    depth = camera.render_depth(joints)
    pose = camera.keypoints(joints, layout("openpose18"))
    whole = pose.keypoints.copy()
    whole[:, :2] = np.floor(whole[:, :2])  # on whole pixels, as the reference's OpenDR poses give them
    poses = [Pose2D(pose.layout, whole, pose.person_id)]

    def ours() -> GesturingRefinery:
        return GesturingRefinery(workplane, cell.camera.intrinsics, cell.gesture, cell.robot.base_from_workplane)

    def reference() -> ReferenceRefinery:
        return ReferenceRefinery(workplane, cell.camera.intrinsics, depth_scale_m=cell.camera.depth_scale_m)

    rounds: dict[str, list[float]] = {"ours": [], "reference": []}
    impls: dict[str, Any] = {"ours": ours(), "reference": reference()}
    stamps = dict.fromkeys(impls, 0.0)
    for _ in range(repeats):  # interleaved: both see the same machine state
        for name, impl in impls.items():
            stamp = stamps[name]
            start = time.process_time()
            for _ in range(frames):
                stamp += 1 / FPS
                impl.process(stamp, poses, depth)
            rounds[name].append((time.process_time() - start) / frames * 1e6)
            stamps[name] = stamp
    times = {name: statistics.median(r) for name, r in rounds.items()}
    stamp = stamps["ours"]
    ours_xy = impls["ours"].latest("right", stamp).xy
    ref_xy = workplane.workplane_from_camera(impls["reference"].process(stamps["reference"], poses, depth)["right"])[:2]
    accuracy = {c: _accuracy(c, cell, camera, workplane, ours(), reference(), accuracy_frames) for c in CONDITIONS}
    return {
        "us_per_frame": round(times["ours"], 2),
        "reference_us_per_frame": round(times["reference"], 2),
        "speedup": round(times["reference"] / times["ours"], 2),
        "frames": frames,
        "repeats": repeats,
        "image": [cell.camera.intrinsics.width, cell.camera.intrinsics.height],
        "clean_agreement_m": float(np.hypot(ours_xy[0] - ref_xy[0], ours_xy[1] - ref_xy[1])),
        "accuracy": accuracy,
        "wrong_m": WRONG_M,
        "goal_us_per_frame": 50.0,
    }


def _accuracy(condition: str, cell: CellConfig, camera: SimulatedCamera, workplane: Workplane,
              ours: GesturingRefinery, reference: ReferenceRefinery, n: int) -> dict[str, Any]:  # fmt: skip
    """Wrong frames (and published frames) of both refineries on ``n`` frames of ``condition``."""
    rng = np.random.default_rng(CONDITIONS.index(condition))
    aim = (0.30, 0.30)
    wrong = {"ours": 0, "reference": 0}
    published = {"ours": 0, "reference": 0}
    for i, (poses, depth, pointing) in enumerate(_frames(condition, cell, camera, aim, rng, n)):
        t = i / FPS
        operator = next(f for f in ours.process(t, poses, depth) if f.person_id == 0)
        mine = operator.points.get("right")  # what reaches the snap inputs this frame
        got = {"ours": None if mine is None else mine.xy}
        ref = reference.process(t, poses, depth)["right"]
        got["reference"] = None if ref is None else tuple(workplane.workplane_from_camera(ref)[:2].tolist())
        for name, xy in got.items():
            if xy is None:
                continue
            published[name] += 1
            off = not pointing or not np.isfinite(xy).all() or np.hypot(xy[0] - aim[0], xy[1] - aim[1]) > WRONG_M
            wrong[name] += bool(off)
    return {"frames": n, "wrong": wrong, "published": published}


def _frames(condition: str, cell: CellConfig, camera: SimulatedCamera, aim: tuple[float, float],
            rng: np.random.Generator, n: int) -> Any:  # fmt: skip
    """``n`` frames of ``condition``: (poses, depth, whether the operator is pointing)."""
    kl = layout("openpose18")
    pointing_joints = skeleton(cell.operator, {"right": aim})
    resting_joints = skeleton(cell.operator, {})
    bystander = skeleton(dataclasses.replace(cell.operator, position=(0.80, 0.95)), {"right": (0.60, 0.15)})

    def scene(joints: Any) -> DepthImage:  # the bystander's joints drawn as discs beside the operator's body
        extra = {f"bystander_{k}": v for k, v in bystander.items()} if condition == "bystander" else {}
        return camera.render_depth({**joints, **extra}, noise_m=0.002, rng=rng)

    depths = {True: scene(pointing_joints), False: scene(resting_joints) if condition == "arm_lowered" else None}
    for i in range(n):
        lowered = condition == "arm_lowered" and i >= n // 2
        joints = resting_joints if lowered else pointing_joints
        depth = depths[not lowered]
        assert depth is not None
        poses = [camera.keypoints(joints, kl, noise_px=1.0, rng=rng, person_id=0)]
        if condition == "bystander":
            poses.append(camera.keypoints(bystander, kl, noise_px=1.0, rng=rng, person_id=1))
        if condition == "depth_holes" and rng.random() < 0.2:
            depth = _with_hole(depth, poses[0], kl.index("right_wrist"))
        if condition == "missing_wrist" and rng.random() < 0.2:
            kp = poses[0].keypoints.copy()
            kp[kl.index("right_wrist")] = (-1.0, -1.0, 0.0)
            poses[0] = Pose2D(kl, kp, 0)
        yield poses, depth, not lowered


def _with_hole(depth: DepthImage, pose: Pose2D, index: int | None, radius: int = 1) -> DepthImage:
    """A RealSense hole (zero depth) of 3 x 3 pixels at a keypoint."""
    assert index is not None
    u, v = (round(float(c)) for c in pose.keypoints[index][:2])
    data = np.array(depth.data, copy=True)
    data[max(v - radius, 0) : v + radius + 1, max(u - radius, 0) : u + radius + 1] = 0
    return DepthImage(data, depth.scale_m)
