"""``python -m app ros NODE``: the cell's ROS nodes.

- ``robot``: the simulated robot behind the ``Pick``/``Place``/``Give`` action servers.
"""

from __future__ import annotations

import argparse
import time

import rospy

from app.ros.robot_server import RobotActionServers
from app.sim.robot import SimulatedRobot
from app.sim.world import World
from modalities.cell import CellConfig


def robot(cell: CellConfig) -> None:
    rospy.init_node("sim_robot")
    start = time.monotonic()
    world = World(cell.objects, cell.areas)
    sim = SimulatedRobot(world, lambda: time.monotonic() - start, cell.robot.base_from_workplane)
    RobotActionServers(sim)
    rospy.loginfo("simulated robot: pick, place and give action servers up")
    rospy.spin()


NODES = {"robot": robot}


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    NODES[args.node](cell)
    return 0
