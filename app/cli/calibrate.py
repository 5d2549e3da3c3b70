"""`python -m app calibrate aruco|corners`: the workplane from markers or clicked corners."""

from __future__ import annotations

import argparse
from typing import Any

from app.cli import print_json
from app.cli.errors import InputError
from app.cli.images import read_color, read_depth
from modalities.calibration import corners_from_aruco, corners_from_pixels
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.workplane import Workplane


def parse_pixel(text: str) -> tuple[float, float]:
    try:
        u, v = (float(x) for x in text.split(","))
    except ValueError:
        raise InputError(f"--pixels: expected U,V (two numbers with a comma), got {text!r}") from None
    return u, v


def main(args: argparse.Namespace) -> int:
    intrinsics = CameraIntrinsics.from_file(args.intrinsics)
    extra: dict[str, Any] = {}
    if args.method == "aruco":
        images = [read_color(p, intrinsics) for p in args.image]
        depths = [read_depth(p, args.depth_scale, intrinsics) for p in args.depth]
        found = corners_from_aruco(
            images,
            intrinsics,
            depths=depths,
            dictionary=args.dictionary,
            ids=args.ids,
            marker_size_m=args.marker_size,
            image_names=args.image,
        )
        corners, source = found.corners_camera, f"aruco_{found.method}"
        extra = {
            "detections": list(found.detections),
            "spread_m": [round(s, 6) for s in found.spread_m],
        }
    else:
        read_color(args.color, intrinsics)  # the pixels refer to it: it must exist and match
        depth = read_depth(args.depth, args.depth_scale, intrinsics)
        corners = corners_from_pixels([parse_pixel(p) for p in args.pixels], depth, intrinsics)
        source = "corners"
    workplane = Workplane.from_corners(corners, source=source, camera_frame=args.frame)
    if args.out:
        workplane.save(args.out)
    report = workplane.to_dict() | extra
    if args.json:
        print_json(report)
    else:
        w, h = workplane.size_m
        print(
            f"workplane from {source}: {w * 100:.1f} x {h * 100:.1f} cm, "
            f"planarity residual {workplane.rms_residual_m * 1000:.1f} mm rms"
        )
        for name, c in zip(report["corner_order"], report["corners_camera"], strict=True):
            print(f"  {name:12s} [{c[0]:+.4f}, {c[1]:+.4f}, {c[2]:+.4f}] m (camera frame)")
        if args.out:
            print(f"saved to {args.out}")
    return 0
