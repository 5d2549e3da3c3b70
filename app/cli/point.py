"""`python -m app point`: where each arm of each person points in one RGB-D frame."""

from __future__ import annotations

import argparse
from typing import Any

from app.cell import CellConfig
from app.cli import print_json
from app.cli.images import read_depth
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.keypoints import read_openpose_json
from modalities.refinery import ARMS, ArmSample, GesturingRefinery
from modalities.workplane import Workplane


def arm_report(sample: ArmSample) -> dict[str, Any]:
    return {
        "workplane_xy": None if sample.hit_workplane is None else [round(v, 5) for v in sample.hit_workplane[:2]],
        "camera_xyz": None if sample.hit_camera is None else [round(v, 5) for v in sample.hit_camera],
        "dropped": None if sample.dropped is None else sample.dropped.value,
    }


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    intrinsics = CameraIntrinsics.from_file(args.intrinsics)
    workplane = Workplane.load(args.workplane)
    depth = read_depth(args.depth, args.depth_scale, intrinsics)
    poses = read_openpose_json(args.keypoints, args.layout)
    refinery = GesturingRefinery(workplane, intrinsics, cell.gesture)
    frames = refinery.process(0.0, poses, depth)
    report: dict[str, list[dict[str, Any]]] = {
        "people": [{"person_id": f.person_id, "arms": {arm: arm_report(f.arms[arm]) for arm in ARMS}} for f in frames]
    }
    if args.json:
        print_json(report)
        return 0
    if not frames:
        print("no people in the keypoints file")
    for person in report["people"]:
        for arm, r in person["arms"].items():
            where = (
                f"board ({r['workplane_xy'][0]:.3f}, {r['workplane_xy'][1]:.3f}) m"
                if r["workplane_xy"]
                else f"dropped: {r['dropped']}"
            )
            print(f"person {person['person_id']} {arm:5s} arm: {where}")
    return 0
