"""Generating the Python modules of ``pointing_cell_msgs`` without catkin, with Debian's
genmsg/genpy: ``genaction.py`` turns each ``.action`` into its ``.msg`` files, ``genmsg_py.py``
turns the ``.msg`` files into a Python package. ``python -m app ros-msgs`` (run by the
bootstrap where ROS is installed) writes it into ``.venv/ros`` and puts that folder and
Debian's dist-packages on the venv's path."""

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
    """The package's Python modules under ``out/pointing_cell_msgs``; ``out`` is returned.

    Raises:
        RosMissingError: genmsg, genpy or a message package the definitions use is not installed.
    """
    missing = [str(p) for p in (GENACTION, GENMSG, *(SHARE / d / "msg" for d in DEPENDENCIES)) if not p.exists()]
    if missing:
        raise RosMissingError(f"ROS message generation needs {', '.join(missing)} (Debian: python3-genpy, "
                         "libactionlib-msgs-dev, ros-std-msgs, ros-geometry-msgs, ros-actionlib-msgs)")  # fmt: skip
    work = out / "_definitions"
    shutil.rmtree(work, ignore_errors=True)
    (work / "msg").mkdir(parents=True)
    for msg in (PACKAGE / "msg").glob("*.msg"):
        shutil.copy(msg, work / "msg" / msg.name)
    for action in sorted((PACKAGE / "action").glob("*.action")):
        _run([str(GENACTION), "-o", str(work / "msg"), str(action)])
    target = out / "pointing_cell_msgs"
    shutil.rmtree(target, ignore_errors=True)
    includes = [f"-Ipointing_cell_msgs:{work / 'msg'}", *(f"-I{d}:{SHARE / d / 'msg'}" for d in DEPENDENCIES)]
    msgs = sorted(str(p) for p in (work / "msg").glob("*.msg"))
    _run([str(GENMSG), "-p", "pointing_cell_msgs", *includes, "-o", str(target / "msg"), *msgs])
    _run([str(GENMSG), "--initpy", "-p", "pointing_cell_msgs", "-o", str(target / "msg")])
    (target / "__init__.py").write_text("")
    shutil.rmtree(work)
    return out


def install_path(out: Path) -> Path:
    """A ``.pth`` file in the running interpreter's site-packages that puts ``out`` and Debian's
    dist-packages (rospy, actionlib, the message packages) after the venv's own packages."""
    pth = Path(sysconfig.get_paths()["purelib"]) / "pointing_cell_ros.pth"
    pth.write_text(f"{out}\n{DIST_PACKAGES}\n")
    return pth
