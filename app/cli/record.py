"""`python -m app record --camera realsense|folder:DIR --out DIR [--frames N]`: save RGB-D
frames into a folder that `--camera folder:DIR` plays back."""

from __future__ import annotations

import argparse
import sys

from app.runtime.cameras import open_camera
from modalities.cameras.folder import FolderRecorder


def main(args: argparse.Namespace) -> int:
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
