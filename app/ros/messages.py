"""Generating ``pointing_cell_msgs`` without catkin, with Debian's genmsg/genpy:
``genaction.py`` turns each ``.action`` into its ``.msg`` files, ``genmsg_py.py`` turns the
``.msg`` files into a Python package. ``python -m app ros-msgs`` (run by the bootstrap where ROS
is installed) writes into ``.venv/ros``:

- ``share/pointing_cell_msgs``: the ROS package (``package.xml``, ``msg/`` with the actions'
  messages kept, ``action/``), found by ``rosmsg``, ``rostopic`` and ``rosbag`` through
  ``ROS_PACKAGE_PATH``;
- ``python/pointing_cell_msgs``: its Python modules, on the venv's path (a ``.pth`` file) and,
  for Debian's own tools, on ``PYTHONPATH``;
- ``pointing_cell``: the launch package (launch files, the default cell, ``cell_node``);
- ``setup.sh``: the environment the README documents (``. .venv/ros/setup.sh``).
"""

from __future__ import annotations

import shutil
import subprocess
import sysconfig
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent / "pointing_cell_msgs"
GENACTION = Path("/usr/lib/actionlib_msgs/genaction.py")
GENMSG = Path("/usr/lib/genpy/genmsg_py.py")
SHARE = Path("/usr/share")
DEPENDENCIES = ("std_msgs", "geometry_msgs", "actionlib_msgs")
DIST_PACKAGES = Path("/usr/lib/python3/dist-packages")
DEBIAN_PYTHON = "/usr/bin/python3"


class RosMissingError(RuntimeError):
    """Debian's ROS packages are not installed."""


def _run(args: list[str]) -> None:
    """A generator script, on Debian's interpreter (genpy lives in its dist-packages)."""
    result = subprocess.run([DEBIAN_PYTHON, *args], capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(args[:2])} failed: {result.stderr.strip()[-800:]}")


def generate(out: Path) -> Path:
    """The package under ``out/share/pointing_cell_msgs`` and its Python modules under
    ``out/python/pointing_cell_msgs``; ``out`` is returned.

    Raises:
        RosMissingError: genmsg, genpy or a message package the definitions use is not installed.
    """
    missing = [str(p) for p in (GENACTION, GENMSG, *(SHARE / d / "msg" for d in DEPENDENCIES)) if not p.exists()]
    if missing:
        raise RosMissingError(f"ROS message generation needs {', '.join(missing)} (Debian: python3-genpy, "
                         "libactionlib-msgs-dev, ros-std-msgs, ros-geometry-msgs, ros-actionlib-msgs)")  # fmt: skip
    share = out / "share" / "pointing_cell_msgs"
    shutil.rmtree(share, ignore_errors=True)
    (share / "msg").mkdir(parents=True)
    shutil.copy(PACKAGE / "package.xml", share / "package.xml")
    shutil.copytree(PACKAGE / "action", share / "action")
    for msg in (PACKAGE / "msg").glob("*.msg"):
        shutil.copy(msg, share / "msg" / msg.name)
    for action in sorted((PACKAGE / "action").glob("*.action")):
        _run([str(GENACTION), "-o", str(share / "msg"), str(action)])
    target = out / "python" / "pointing_cell_msgs"
    shutil.rmtree(target, ignore_errors=True)
    shutil.rmtree(out / "pointing_cell_msgs", ignore_errors=True)  # where an earlier layout put the modules
    includes = [f"-Ipointing_cell_msgs:{share / 'msg'}", *(f"-I{d}:{SHARE / d / 'msg'}" for d in DEPENDENCIES)]
    msgs = sorted(str(p) for p in (share / "msg").glob("*.msg"))
    _run([str(GENMSG), "-p", "pointing_cell_msgs", *includes, "-o", str(target / "msg"), *msgs])
    _run([str(GENMSG), "--initpy", "-p", "pointing_cell_msgs", "-o", str(target / "msg")])
    (target / "__init__.py").write_text("")
    return out


SETUP = """# The pointing cell's ROS environment: `. .venv/ros/setup.sh` (any shell), then Debian's
# rosmsg, rostopic, rosbag and roslaunch know the cell's messages, actions and launch files.
export ROS_PACKAGE_PATH="{out}${{ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}}"
export PYTHONPATH="{out}/python${{PYTHONPATH:+:$PYTHONPATH}}"
"""


def write_setup(out: Path) -> Path:
    """``out/setup.sh``: ``ROS_PACKAGE_PATH`` and ``PYTHONPATH`` for Debian's ROS tools."""
    setup = out / "setup.sh"
    setup.write_text(SETUP.format(out=out))
    return setup


LAUNCH = Path(__file__).resolve().parent / "launch"
CELL = Path(__file__).resolve().parent.parent.parent / "config" / "cell.yaml"
NODE_SCRIPT = """#!{python}
# A node of the pointing cell for roslaunch: `cell_node NODE [options]` is `python -m app ros NODE`.
# roslaunch's remappings (name:=value, __name:=..., __log:=...) stay in sys.argv for rospy; the
# command line takes them (see app.cli.parse).
import sys

from app.cli import main

sys.exit(main(["ros", *sys.argv[1:]]))
"""


def write_launch_package(out: Path, python: str) -> Path:
    """``out/pointing_cell``: a ROS package (``package.xml``, the launch files, the default cell
    and ``cell_node``, run by ``python``) that roslaunch finds with ``ROS_PACKAGE_PATH=out``."""
    package = out / "pointing_cell"
    shutil.rmtree(package, ignore_errors=True)
    (package / "launch").mkdir(parents=True)
    (package / "package.xml").write_text(
        '<?xml version="1.0"?>\n<package format="2"><name>pointing_cell</name><version>0.1.0</version>'
        "<description>The pointing cell's nodes and launch files.</description>"
        '<maintainer email="cell@example.com">pointing-cell</maintainer><license>Apache-2.0</license></package>\n'
    )
    for launch in LAUNCH.glob("*.launch"):
        shutil.copy(launch, package / "launch" / launch.name)
    (package / "cell.yaml").symlink_to(CELL)
    script = package / "cell_node"
    script.write_text(NODE_SCRIPT.format(python=python))
    script.chmod(0o755)
    return package


def install_path(out: Path) -> Path:
    """A ``.pth`` file in the running interpreter's site-packages that puts ``out/python`` and Debian's
    dist-packages (rospy, actionlib, the message packages) after the venv's own packages."""
    pth = Path(sysconfig.get_paths()["purelib"]) / "pointing_cell_ros.pth"
    pth.write_text(f"{out / 'python'}\n{DIST_PACKAGES}\n")
    return pth
