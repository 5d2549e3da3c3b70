"""`python -m app pose --image IMG [--json] [--annotate OUT]`: the people in one image."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from app.cli import print_json
from app.cli.images import read_color, write_image
from modalities.keypoints import Pose2D, layout
from modalities.pose.blazepose import BlazePose

COCO = layout("coco17")
# limbs drawn on the annotated image (COCO names)
LIMBS = [("left_shoulder", "right_shoulder"), ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
         ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"), ("left_shoulder", "left_hip"),
         ("right_shoulder", "right_hip"), ("left_hip", "right_hip"), ("left_hip", "left_knee"),
         ("left_knee", "left_ankle"), ("right_hip", "right_knee"), ("right_knee", "right_ankle")]  # fmt: skip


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


def annotate(image_bgr: NDArray[np.uint8], people: list[dict[str, Any]], min_conf: float = 0.3) -> NDArray[np.uint8]:
    out = image_bgr.copy()
    for person in people:
        k = person["keypoints"]
        for a, b in LIMBS:
            if a in k and b in k and min(k[a][2], k[b][2]) >= min_conf:
                cv2.line(out, (round(k[a][0]), round(k[a][1])), (round(k[b][0]), round(k[b][1])), (0, 200, 255), 2)
        for name, (u, v, c) in k.items():
            if c >= min_conf:
                colour = (60, 60, 230) if name.startswith("right") else (230, 120, 40)
                cv2.circle(out, (round(u), round(v)), 4, colour, -1)
    return out


def main(args: argparse.Namespace) -> int:
    image = read_color(args.image)
    estimator = BlazePose(Path(args.models) if args.models else None, threads=args.threads)
    poses = estimator.estimate(np.ascontiguousarray(image[:, :, ::-1]))
    people: list[dict[str, Any]] = [{"layout": p.layout.name, "keypoints": coco_keypoints(p)} for p in poses]
    if args.annotate:
        write_image(args.annotate, annotate(image, people))  # says so when nothing could be written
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
