"""`python -m app ros-msgs [--out DIR]`: generate the cell's ROS messages and actions."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from app.cli.commands import add_command
from app.cli.options import Subparsers
from app.ros.messages import RosMissingError, generate, install_path, write_launch_package, write_setup


def main(args: argparse.Namespace) -> int:
    try:
        out = generate(Path(args.out).resolve())
    except RosMissingError as e:
        print(f"ros-msgs: skipped: {e}", file=sys.stderr)
        return 0 if args.if_installed else 2
    pth = install_path(out)
    package = write_launch_package(out, sys.executable)
    setup = write_setup(out)
    print(f"ros-msgs: pointing_cell_msgs in {out}; path in {pth}; launch files in {package}; "
          f"the tools' environment: . {setup}", file=sys.stderr)  # fmt: skip
    return 0


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app ros-msgs --help``)."""
    ros_msgs = add_command(sub, "ros-msgs")
    ros_msgs.add_argument("--out", default=".venv/ros", help="where the Python package goes (default: %(default)s)")
    ros_msgs.add_argument("--if-installed", action="store_true", help="skip quietly (exit 0) where ROS is missing")
    ros_msgs.set_defaults(run=main)
