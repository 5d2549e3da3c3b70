"""`python -m app record --camera realsense|folder:DIR|sim --out DIR [--frames N]`: save RGB-D
frames into a folder that `--camera folder:DIR` plays back and `calibrate aruco` reads
(``sim``: the simulated cell of ``--cell`` rendered, :mod:`app.sim.rendering`)."""

from __future__ import annotations

import argparse
import sys

from app.cell import CellConfig
from app.cli.commands import add_command
from app.cli.options import DEFAULT_CELL, Subparsers, at_least, output_folder
from app.runtime.cameras import open_camera
from modalities.cameras import Camera
from modalities.cameras.folder import FolderRecorder


def main(args: argparse.Namespace) -> int:
    camera: Camera
    if args.camera == "sim":  # the simulated cell's camera, rendered
        from app.sim.rendering import RenderedCamera

        camera = RenderedCamera(CellConfig.load(args.cell), fps=args.fps)
    else:
        camera = open_camera(args.camera, args.width, args.height, args.fps)
    depth_scale = getattr(camera, "depth_scale_m", 0.001)
    recorder = FolderRecorder(args.out, camera.intrinsics, depth_scale, camera.frame_id)
    try:
        while args.frames is None or recorder.count < args.frames:
            frame = camera.read()
            if frame is None:
                break
            recorder.write(frame)
            if sys.stderr.isatty():
                sys.stderr.write(f"\rrecorded {recorder.count} frames")
    except KeyboardInterrupt:
        pass
    finally:
        recorder.close()
        camera.close()
    print(f"{args.out}: {recorder.count} frames ({camera.intrinsics.width}x{camera.intrinsics.height})")
    return 0


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app record --help``)."""
    record = add_command(sub, "record")
    record.add_argument("--camera", required=True,
                        help="realsense[:SERIAL], folder:DIR or sim (the cell of --cell, rendered)")  # fmt: skip
    record.add_argument("--cell", default=str(DEFAULT_CELL), help="sim: the cell rendered (default: %(default)s)")
    record.add_argument("--out", type=output_folder, required=True, help="the new recording's folder")
    record.add_argument("--frames", type=at_least(1), help="stop after this many frames (default: Ctrl-C)")
    record.add_argument("--width", type=at_least(1), default=1280, help="realsense: image width")
    record.add_argument("--height", type=at_least(1), default=720, help="realsense: image height")
    record.add_argument("--fps", type=at_least(1), default=30, help="realsense, sim: frames per second")
    record.set_defaults(run=main)
