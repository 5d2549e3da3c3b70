"""`python -m app calibrate aruco|corners`: the workplane from markers or clicked corners."""

from __future__ import annotations

import argparse
from typing import Any

from app.cell import CellConfig
from app.cli.calibrate_operator import add_parser as add_operator_parser
from app.cli.commands import add_command, add_subcommand
from app.cli.options import DEFAULT_CELL, Subparsers, output_file, positive_number, print_json
from app.errors import InputError
from app.runtime.images import read_color, read_depth, write_image
from modalities.calibration import corners_from_aruco, corners_from_pixels
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.schema import load_yaml
from modalities.workplane import Workplane, WorkplaneError


def parse_pixel(text: str) -> tuple[float, float]:
    try:
        u, v = (float(x) for x in text.split(","))
    except ValueError:
        raise InputError(f"--pixels: expected U,V (two numbers with a comma), got {text!r}") from None
    return u, v


BOARD_SIZE_TOLERANCE = 0.15  # of each side: more is a wrong marker size or another board


def _check_board_size(workplane: Workplane, cell: CellConfig, monocular: bool, marker_size: float) -> None:
    """The calibrated board must be the cell's (``board.size``), within BOARD_SIZE_TOLERANCE."""
    (w, h), (cw, ch) = workplane.size_m, cell.board.size
    if abs(w - cw) <= BOARD_SIZE_TOLERANCE * cw and abs(h - ch) <= BOARD_SIZE_TOLERANCE * ch:
        return
    measured = (
        f"the board came out {w * 100:.1f} x {h * 100:.1f} cm, {cell.source} says {cw * 100:.0f} x {ch * 100:.0f}"
    )
    if monocular:
        raise InputError(f"--marker-size {marker_size}: {measured}; without depth the size scales with the "
                         "markers' side: is that the printed one, in metres?")  # fmt: skip
    raise InputError(f"--cell {cell.source}: {measured} (measured with depth): is board.size right, or is it "
                     "another board?")  # fmt: skip


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    board = cell.board  # what the cell has is the default of what the command line does not say
    args.frame = args.frame or cell.camera.frame
    if args.method == "aruco":
        args.dictionary = args.dictionary or board.marker_dictionary
        args.ids = args.ids or list(board.marker_ids)
        args.marker_size = args.marker_size or board.marker_size_m
    camera = load_yaml(args.intrinsics)
    intrinsics = CameraIntrinsics.from_section(camera)
    if args.depth_scale is None:  # a recorded folder's camera.yaml says its depth units
        args.depth_scale = camera.number("depth_scale_m", 0.001, min=0.0, exclusive_min=True)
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
        images = [read_color(args.color, intrinsics)]  # the pixels refer to it: it must exist and match
        depth = read_depth(args.depth, args.depth_scale, intrinsics)
        corners = corners_from_pixels([parse_pixel(p) for p in args.pixels], depth, intrinsics)
        source = "corners"
    monocular = source == "aruco_pose"  # marker poses alone: their scale is the marker side
    try:
        workplane = Workplane.from_corners(corners, source=source, camera_frame=args.frame)
    except WorkplaneError as exc:
        if monocular:
            raise InputError(f"--marker-size {args.marker_size}: {exc}; without depth the corners scale with "
                             "the markers' side: is that the printed one, in metres?") from exc  # fmt: skip
        raise
    if args.method == "aruco":
        _check_board_size(workplane, cell, monocular, args.marker_size)
    if args.out:
        workplane.save(args.out)
    if args.annotate:
        _annotate(args, images[0], intrinsics, workplane)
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
        if args.annotate:
            print(f"picture: {args.annotate}")
    return 0


def _annotate(args: argparse.Namespace, image: Any, intrinsics: CameraIntrinsics, workplane: Workplane) -> None:
    """The picture of what was used: the (first) image with the markers found, the corners
    and the board's outline."""
    from app.runtime.annotation import draw_calibration
    from modalities.calibration import detect_markers

    if args.method == "aruco":
        drawn = draw_calibration(image, detect_markers(image, args.dictionary), args.ids, workplane, intrinsics)
    else:
        drawn = draw_calibration(image, {}, (), workplane, intrinsics, [parse_pixel(p) for p in args.pixels])
    write_image(args.annotate, drawn)


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app calibrate --help``)."""
    calibrate = add_command(sub, "calibrate")
    cal = calibrate.add_subparsers(dest="method", required=True, metavar="METHOD")
    aruco = add_subcommand(cal, "aruco", "the workplane's corners from 4 ArUco markers centred on them")
    aruco.add_argument("--image", action="append", required=True, help="colour image (repeat to average)")
    aruco.add_argument(
        "--depth",
        action="append",
        default=[],
        help="aligned 16-bit depth PNG (one, or one per image; default: none, the corners from the marker poses)",
    )
    aruco.add_argument(
        "--intrinsics", required=True, help="camera_info, RealSense-style YAML, or a recorded folder's camera.yaml"
    )
    aruco.add_argument(
        "--dictionary", help="the markers' ArUco dictionary (default: the cell's board.markers.dictionary)"
    )
    aruco.add_argument("--ids", type=int, nargs=4, metavar="ID",
                       help="lower-left, upper-left, upper-right, lower-right "
                       "(default: the cell's board.markers.ids)")  # fmt: skip
    aruco.add_argument("--marker-size", type=positive_number,
                       help="marker side in metres (default: the cell's board.markers.size)")  # fmt: skip
    aruco.add_argument("--cell", default=str(DEFAULT_CELL),
                       help="the cell whose board this is: its size is checked, its markers and camera frame are "
                       "the defaults (default: %(default)s)")  # fmt: skip
    _calibration_outputs(aruco)
    aruco.set_defaults(run=main)
    corners = add_subcommand(cal, "corners", "the workplane's corners from 4 clicked pixels on RGB-D")
    corners.add_argument("--color", required=True, help="colour image the pixels were clicked on")
    corners.add_argument("--depth", required=True, help="aligned 16-bit depth PNG")
    corners.add_argument(
        "--intrinsics", required=True, help="camera_info, RealSense-style YAML, or a recorded folder's camera.yaml"
    )
    corners.add_argument(
        "--pixels",
        nargs=4,
        required=True,
        metavar="U,V",
        help="lower-left, upper-left, upper-right, lower-right",
    )
    corners.add_argument("--cell", default=str(DEFAULT_CELL),
                         help="the cell whose camera this is: its frame is the default "
                         "(default: %(default)s)")  # fmt: skip
    _calibration_outputs(corners)
    corners.set_defaults(run=main)
    add_operator_parser(cal)


def _calibration_outputs(p: argparse.ArgumentParser) -> None:
    p.add_argument("--depth-scale", type=positive_number,
                   help="metres per depth unit (default: --intrinsics' depth_scale_m where it is a recorded folder's "
                        "camera.yaml, else 0.001)")  # fmt: skip
    p.add_argument("--frame", help="camera frame name (default: the cell's camera.frame)")
    p.add_argument("--out", type=output_file(".yaml", ".yml"), help="write the workplane YAML here")
    p.add_argument("--annotate", type=output_file(".png", ".jpg", ".jpeg"), metavar="OUT.png",
                   help="write a picture: the markers found and their ids, the corners, the board's outline, the "
                   "planarity residual")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON")
