"""`make demo` / `python -m app demo`: the most complete job the project does so far, on the
simulated default cell with no devices.

1. The simulated camera renders the ArUco calibration board (with blur and noise) and its
   depth; the workplane is calibrated from it, and compared with the truth.
2. The simulated operator points at every object and every place area, with their right hand
   and then their left, for 20 frames each (30 fps, noisy keypoints and depth); the gesturing
   refinery turns the frames into gesture points, printed beside the intended targets.
3. Snap-to-target on those gesture points: the gesture and speech servers are asked in
   parallel through the decision layer's first-valid selection, for objects (also with a
   spoken group, the paper's T2 flow) and place areas.
4. A projection picture of the pointing is written to ``--out``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from py_trees.common import Status

from app.images import write_image
from app.projection import draw_projection
from app.sim.camera import SimulatedCamera
from app.sim.operator import skeleton
from modalities.calibration import corners_from_aruco
from modalities.cell import CellConfig
from modalities.detection import Detection, DetectionFilter
from modalities.keypoints import layout
from modalities.refinery import GesturePoint, GesturingRefinery, PersonFrame
from modalities.speech import UtteranceParser
from modalities.workplane import CORNER_NAMES, Workplane
from skills.clock import ManualClock
from skills.snap.factory import create_servers
from skills.snap.goal import SnapResult, TargetType
from skills.snap.inputs import SnapInputs
from trees.snap import create_snap_selection, snap_blackboard

FPS = 30.0
FRAMES_PER_TARGET = 20
KEYPOINT_NOISE_PX = 1.5
DEPTH_NOISE_M = 0.002


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    rng = np.random.default_rng(args.seed)
    mount = cell.camera
    camera = SimulatedCamera(mount.intrinsics, mount.camera_from_workplane, mount.depth_scale_m)
    print(
        f"cell: {cell.name} ({cell.source}); board {cell.board.size[0] * 100:.0f} x {cell.board.size[1] * 100:.0f} cm, "
        f"camera {mount.intrinsics.width}x{mount.intrinsics.height}"
    )

    # 1. calibration from the rendered ArUco board
    images = [camera.render_board(cell.board, blur_px=0.8, noise=3.0, rng=rng) for _ in range(3)]
    table = camera.table_depth_m()
    depth = camera.render_depth(table=table, noise_m=DEPTH_NOISE_M, rng=rng)
    found = corners_from_aruco(
        images,
        mount.intrinsics,
        depths=[depth],
        dictionary=cell.board.marker_dictionary,
        ids=cell.board.marker_ids,
        marker_size_m=cell.board.marker_size_m,
    )
    workplane = Workplane.from_corners(found.corners_camera, source="aruco_depth", camera_frame=mount.frame)
    truth = mount.camera_from_workplane.apply(cell.board.corners_workplane)
    errors_mm = np.linalg.norm(found.corners_camera - truth, axis=1) * 1000
    print("\n1. workplane from ArUco markers + depth (3 images):")
    for name, err in zip(CORNER_NAMES, errors_mm, strict=True):
        print(f"   {name:12s} {err:5.1f} mm from the true corner")
    w, h = workplane.size_m
    print(f"   board {w * 100:.1f} x {h * 100:.1f} cm, planarity {workplane.rms_residual_m * 1000:.1f} mm rms")

    # 2. pointing at every object and area, each hand
    refinery = GesturingRefinery(workplane, mount.intrinsics, cell.gesture, cell.robot.base_from_workplane)
    kp_layout = layout("openpose18")
    targets = [(o.id, o.at) for o in cell.objects] + [(a.id, a.center) for a in cell.areas.values()]
    stamp = 0.0
    last_frames: list[PersonFrame] = []
    shown: list[GesturePoint] = []
    print(
        f"\n2. the operator points at {len(targets)} targets with each hand "
        f"({FRAMES_PER_TARGET} frames each, keypoint noise {KEYPOINT_NOISE_PX} px, "
        f"depth noise {DEPTH_NOISE_M * 1000:.0f} mm)"
    )
    print("   hand   target       intended (m)      pointed (m)       error   spread  samples")
    errors: dict[str, list[float]] = {"right": [], "left": []}
    for arm in ("right", "left"):
        for target_id, at in targets:
            joints = skeleton(cell.operator, {arm: at})
            scene = camera.render_depth(joints, table=table).metres()
            point: GesturePoint | None = None
            for _ in range(FRAMES_PER_TARGET):
                stamp += 1 / FPS
                frame_depth = camera.render_depth(table=scene, noise_m=DEPTH_NOISE_M, rng=rng)
                pose = camera.keypoints(joints, kp_layout, noise_px=KEYPOINT_NOISE_PX, rng=rng)
                frames = refinery.process(stamp, [pose], frame_depth)
                point = frames[0].points.get(arm, point) if frames else point
                last_frames = frames
            stamp += 1.0  # the arm rests between targets: the buffer goes stale
            if point is None:
                print(f"   {arm:6s} {target_id:12s} ({at[0]:.3f}, {at[1]:.3f})    no point")
                continue
            err = math.dist(point.xy, at)
            errors[arm].append(err)
            shown.append(point)
            print(
                f"   {arm:6s} {target_id:12s} ({at[0]:.3f}, {at[1]:.3f})    ({point.xy[0]:.3f}, {point.xy[1]:.3f})    "
                f"{err * 100:4.1f} cm  {point.spread_m * 100:4.1f} cm  {point.samples}"
            )
    for arm, errs in errors.items():
        if errs:
            print(f"   {arm} hand: mean error {np.mean(errs) * 100:.2f} cm over {len(errs)} targets")
    drops = ", ".join(f"{r.value} {n}" for r, n in refinery.drops.most_common()) or "none"
    print(f"   refinery: {refinery.hits} hits; dropped samples: {drops}")
    print("   (the operator here points exactly; the paper's pointing error model comes with the simulated cell)")

    # 3. snap-to-target
    print("\n3. snap-to-target (gesture and speech servers in parallel, first valid answer wins):")
    obj, area = TargetType.OBJECT, TargetType.AREA
    selections: list[tuple[str, str | tuple[float, float], TargetType, str | None]] = [
        ("right", "bb2", obj, None),
        ("right", "sb3", obj, None),
        ("left", "bb4", obj, None),
        ("right", (0.35, 0.24), obj, "the big bolt"),  # as near sb2 as bb2: speech narrows to big bolts
        ("right", "right_area", area, None),
        ("left", (0.56, 0.58), area, None),  # beside the left area: the nearest area centre is chosen
    ]
    snap = SnapDemo(cell, camera, workplane, table, rng)
    for arm, target, kind, said in selections:
        snap.select(arm, target, kind, said)

    # 4. picture
    out = Path(args.out)
    picture = draw_projection(
        images[0],
        workplane,
        mount.intrinsics,
        last_frames,
        shown,
        targets_camera=[mount.camera_from_workplane.apply([*at, 0.0]) for _, at in targets],
    )
    write_image(out / "pointing.png", picture)
    print(
        f"\n4. projection picture: {out / 'pointing.png'} (targets: black crosses; pointed: red right hand, "
        "blue left hand; arrows: the last frame's rays)"
    )
    return 0


class SnapDemo:
    """The operator points (and maybe speaks) until the object or area selection answers."""

    def __init__(
        self,
        cell: CellConfig,
        camera: SimulatedCamera,
        workplane: Workplane,
        table: NDArray[np.float64],
        rng: np.random.Generator,
    ) -> None:
        self.cell, self.camera, self.table, self.rng = cell, camera, table, rng
        self.clock = ManualClock(1000.0)
        self.refinery = GesturingRefinery(
            workplane, cell.camera.intrinsics, cell.gesture, cell.robot.base_from_workplane
        )
        self.inputs = SnapInputs(DetectionFilter(cell.detection))
        self.servers = create_servers(cell, self.inputs, self.clock)
        self.parser = UtteranceParser(cell)
        self.blackboard = snap_blackboard("demo")
        self.positions = {o.id: o.at for o in cell.objects} | {a.id: a.center for a in cell.areas.values()}
        to_base = cell.robot.base_from_workplane
        self.objects = [(o.class_id, o.id, tuple(to_base.apply([*o.at, 0.0]).tolist())) for o in cell.objects]

    def select(self, arm: str, target: str | tuple[float, float], kind: TargetType, said: str | None) -> None:
        """Point at ``target`` (an object or area id, or a board point) until ``kind`` is selected."""
        at = self.positions[target] if isinstance(target, str) else target
        servers = self.cell.snap.servers[kind.value]
        root = create_snap_selection(
            f"Select {kind.value}",
            servers,
            policy=self.cell.snap.policy,
            window_s=self.cell.snap.window_s,
            clock=self.clock,
        )
        for node in root.iterate():
            node.setup(snap_servers=self.servers)
        self.blackboard.set("/snap/target", kind)
        self.blackboard.set("/snap/group", None)
        if said:
            utterance = self.parser.parse(said)
            self.inputs.add_utterance(self.clock(), utterance)
            self.blackboard.set("/snap/group", utterance.object_class or utterance.group)
        joints = skeleton(self.cell.operator, {arm: at})
        scene = self.camera.render_depth(joints, table=self.table).metres()
        frames = 0
        while frames < 300:
            frames += 1
            self.clock.advance(1 / FPS)
            self._detect()
            depth = self.camera.render_depth(
                table=np.where(scene > 0, scene, np.nan), noise_m=DEPTH_NOISE_M, rng=self.rng
            )
            pose = self.camera.keypoints(joints, layout("openpose18"), noise_px=KEYPOINT_NOISE_PX, rng=self.rng)
            for person in self.refinery.process(self.clock(), [pose], depth):
                for point in person.points.values():
                    self.inputs.add_gesture(point)
            root.tick_once()
            if root.status is not Status.RUNNING:
                break
        self.clock.advance(1.0)  # the arm rests before the next selection
        said_txt = f' saying "{said}"' if said else ""
        where = target if isinstance(target, str) else f"({at[0]:.2f}, {at[1]:.2f})"
        result: SnapResult | None = self.blackboard.get("/snap/result")
        if result is None:
            print(f"   {arm:5s} hand at {where}{said_txt}: no selection ({self.blackboard.get('/snap/failure')})")
            return
        extra = " (nearest area centre: the mean was outside every area)" if result.fallback else ""
        print(
            f"   {arm:5s} hand at {where}{said_txt}: {result.target_id} ({result.class_id or 'area'}) by "
            f"{self.blackboard.get('/snap/server')}, confidence {result.confidence:.2f}, "
            f"{frames / FPS:.2f} s{extra}"
        )

    def _detect(self) -> None:
        now = self.clock()
        self.inputs.set_detections([Detection(c, i, p, 0.9, now) for c, i, p in self.objects])
