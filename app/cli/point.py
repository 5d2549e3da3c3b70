"""`python -m app point`: where each arm of each person points in one RGB-D frame, and who
of them the cell's operator policy takes for the operator (the one perception pipeline)."""

from __future__ import annotations

import argparse
from typing import Any

from app.cell import CellConfig
from app.cli.commands import add_command
from app.cli.options import DEFAULT_CELL, Subparsers, output_file, positive_number, print_json
from app.errors import InputError
from app.runtime.annotation import depth_picture, draw_pointing
from app.runtime.images import read_color, read_depth, write_image
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.keypoints import read_openpose_json
from modalities.refinery import ARMS, ArmSample
from modalities.workplane import Workplane


def arm_report(sample: ArmSample) -> dict[str, Any]:
    return {
        "workplane_xy": None if sample.hit_workplane is None else [round(v, 5) for v in sample.hit_workplane[:2]],
        "camera_xyz": None if sample.hit_camera is None else [round(v, 5) for v in sample.hit_camera],
        "dropped": None if sample.dropped is None else sample.dropped.value,
    }


def main(args: argparse.Namespace) -> int:
    if args.color and not args.annotate:
        raise InputError("--color: the image to draw on with --annotate OUT.png; give --annotate too")
    cell = CellConfig.load(args.cell)
    intrinsics = CameraIntrinsics.from_file(args.intrinsics)
    workplane = Workplane.load(args.workplane)
    depth = read_depth(args.depth, args.depth_scale, intrinsics)
    poses = read_openpose_json(args.keypoints, args.layout)
    image = read_color(args.color, intrinsics) if args.color else depth_picture(depth)  # drawn on with --annotate
    frame, picture = draw_pointing(image, cell, workplane, intrinsics, depth, poses)
    frames = frame.people
    report: dict[str, Any] = {
        "people": [{"person_id": f.person_id, "arms": {arm: arm_report(f.arms[arm]) for arm in ARMS},
                    "standing_xy": None if f.xy_workplane is None else [round(v, 4) for v in f.xy_workplane]}
                   for f in frames],
        "operator": frame.operator,
    }  # fmt: skip
    if args.annotate:
        write_image(args.annotate, picture)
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
    if frames:
        who = "nobody" if frame.operator is None else f"person {frame.operator}"
        policy = cell.operator.policy
        print(f"operator: {who} ({policy.policy} within {policy.zone_radius_m} m of {list(policy.position)})")
    if args.annotate:
        print(f"picture: {args.annotate}")
    return 0


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app point --help``)."""
    point = add_command(sub, "point")
    point.add_argument("--workplane", required=True, help="workplane YAML (from calibrate)")
    point.add_argument("--intrinsics", required=True, help="camera_info or RealSense-style YAML")
    point.add_argument("--depth", required=True, help="aligned 16-bit depth PNG")
    point.add_argument("--depth-scale", type=positive_number, default=0.001, help="metres per depth unit")
    point.add_argument("--keypoints", required=True, help="OpenPose JSON (people[].pose_keypoints_2d)")
    point.add_argument("--layout", required=True, choices=["openpose18", "body25", "coco17", "blazepose33"],
                       help="the keypoints' layout (OpenPose's BODY_25 is body25)")  # fmt: skip
    point.add_argument("--cell", default=str(DEFAULT_CELL), help="cell file for the refinery settings")
    point.add_argument("--color", help="--annotate: draw on this colour image (default: on the depth image)")
    point.add_argument("--annotate", type=output_file(".png", ".jpg", ".jpeg"), metavar="OUT.png",
                       help="write a picture: the skeletons, each arm's ray and hit, why an arm gave none")  # fmt: skip
    point.add_argument("--json", action="store_true", help="print JSON")
    point.set_defaults(run=main)
