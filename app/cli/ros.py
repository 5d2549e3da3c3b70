"""`python -m app ros NODE`: one of the cell's ROS nodes (:mod:`app.ros.nodes`; rospy is
imported only when a node runs)."""

from __future__ import annotations

import argparse

from app.cli.commands import add_command
from app.cli.options import DEFAULT_CELL, Subparsers, add_viewer_options, output_file, positive_number


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app ros --help``)."""
    ros = add_command(sub, "ros")
    ros.add_argument("node", choices=["sim_cell", "robot", "snap", "decision", "gesture", "speech"])
    ros.add_argument("--scenario", help="the session's scenario: sim_cell's operator follows its script, and "
                     "every node works on its world (its cell file, objects and areas; instead of --cell)")  # fmt: skip
    ros.add_argument("--workplane", help="gesture: the workplane YAML (from calibrate)")
    ros.add_argument("--poses", action="store_true", help="gesture: 2-D poses from OpenDR's /opendr/poses topic")
    ros.add_argument("--camera", help="gesture: read realsense[:SERIAL] or folder:DIR and publish its topics")
    ros.add_argument("--loop", action="store_true", help="gesture: play a recorded folder over and over")
    ros.add_argument("--wav", nargs="+", help="speech: recognise these files instead of the microphone")
    ros.add_argument("--seen", action="store_true", help="robot: its world is what /detections shows (a "
                     "simulated robot beside a real camera), not the cell file's objects")  # fmt: skip
    ros.add_argument("--voice", choices=["topic", "espeak", "pyttsx3"], default="topic",
                     help="decision: feedback_text only, or spoken locally too")  # fmt: skip
    add_viewer_options(ros, linger=False)
    ros.add_argument("--record", type=output_file(".mcap"), metavar="OUT.mcap",
                     help="decision: record the session (MCAP, as run records it; replay it: app replay)")  # fmt: skip
    ros.add_argument("--wait", type=positive_number, default=60.0,
                     help="seconds to wait for the ROS master and the nodes this one needs (default 60)")  # fmt: skip
    ros.add_argument("--cell", default=str(DEFAULT_CELL), help="cell file")
    ros.set_defaults(run=main)


def main(args: argparse.Namespace) -> int:
    from app.ros import nodes

    return nodes.main(args)
