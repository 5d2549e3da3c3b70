"""`python -m app pose --image IMG [--json] [--annotate OUT]`: the people in one image."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from app.cli.commands import add_command
from app.cli.options import Subparsers, at_least, output_file, print_json
from app.runtime.annotation import ARM_COLOURS, MIN_CONFIDENCE, OPERATOR, Mark, draw_skeleton, legend
from app.runtime.images import read_color, write_image
from modalities.keypoints import Pose2D, layout
from modalities.pose.blazepose import BlazePose

COCO = layout("coco17")


def coco_keypoints(pose: Pose2D) -> dict[str, list[float]]:
    """The pose's keypoints under COCO-17 names (the person's left and right): name -> [u, v,
    confidence]; joints the pose's layout lacks are left out."""
    out = {}
    for name in COCO.names:
        i = pose.layout.index(name)
        if i is not None:
            u, v, c = pose.keypoints[i]
            out[name] = [round(float(u), 1), round(float(v), 1), round(float(c), 3)]
    return out


def main(args: argparse.Namespace) -> int:
    image = read_color(args.image)
    estimator = BlazePose(Path(args.models) if args.models else None, threads=args.threads)
    poses = estimator.estimate(np.ascontiguousarray(image[:, :, ::-1]))
    people: list[dict[str, Any]] = [{"layout": p.layout.name, "keypoints": coco_keypoints(p)} for p in poses]
    if args.annotate:
        drawn = image.copy()
        for pose in poses:
            draw_skeleton(drawn, pose, OPERATOR)
        legend(drawn, [Mark("line", OPERATOR, f"skeleton: keypoints of confidence >= {MIN_CONFIDENCE}"),
                       Mark("dot", ARM_COLOURS["right"], "the person's right side"),
                       Mark("dot", ARM_COLOURS["left"], "the person's left side")])  # fmt: skip
        write_image(args.annotate, drawn)  # says so when nothing could be written
    if args.json:
        print_json({"people": people})
    else:
        print(f"{args.image}: {len(people)} {'person' if len(people) == 1 else 'people'}")
        for i, person in enumerate(people):
            print(f"  person {i} ({person['layout']}):")
            for name, (u, v, c) in person["keypoints"].items():
                print(f"    {name:15s} {u:7.1f} {v:7.1f}  {c:.2f}")
        if args.annotate:
            print(f"annotated: {args.annotate}")
    return 0


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app pose --help``)."""
    pose = add_command(sub, "pose")
    pose.add_argument("--image", required=True, help="colour image (PNG, JPEG...)")
    pose.add_argument("--json", action="store_true", help="print JSON (COCO keypoint names)")
    pose.add_argument(
        "--annotate",
        type=output_file(".png", ".jpg", ".jpeg"),
        metavar="OUT.png",
        help="write the image with the skeleton drawn",
    )
    pose.add_argument("--models", help="model folder (default: $POINTING_CELL_MODELS or ~/.cache/pointing-cell/models)")
    pose.add_argument("--threads", type=at_least(1), default=2, help="LiteRT threads per model")
    pose.set_defaults(run=main)
