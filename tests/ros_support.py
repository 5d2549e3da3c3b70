"""What the ROS tests share: a real roscore (the session's ``roscore`` fixture; this module is
a pytest plugin of ``conftest.py``), starting and ending the cell's nodes, scenarios, and
waiting for what they say."""

import os
import signal
import subprocess
import sys
import time
import warnings

import pytest

from app.ros.bench import free_port as _free_port  # one way to find a port: the bench's

from .conftest import ROOT


def _terminate(node):
    """SIGTERM once, as roslaunch sends it: a second one while rospy shuts down re-enters its
    signal handler in the middle of a log line and can hang the node (a rospy fault)."""
    if node.poll() is None and not getattr(node, "signalled", False):
        node.terminate()
        node.signalled = True


def _end(node, timeout=30.0):
    """Ends a node with SIGTERM, as roslaunch does. One still running after ``timeout`` (its
    own watchdog ends it 10 s after shutdown) fails the test with every thread's stack (the
    nodes print them on SIGUSR1); one that its watchdog had to end is a warning, with them."""
    _terminate(node)
    try:
        node.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        node.send_signal(signal.SIGUSR1)
        time.sleep(2.0)
        node.kill()
        _, err = node.communicate(timeout=30)
        pytest.fail(f"{node.args[3:]} still ran {timeout:.0f} s after SIGTERM; its threads:\n{str(err)[-20000:]}")
    err = node.stderr.read() if node.stderr is not None else ""
    if "after shutdown; ending now" in str(err):
        warnings.warn(f"{node.args[3:]} hung in its shutdown and was ended by its watchdog:\n{str(err)[-8000:]}",
                      stacklevel=2)  # fmt: skip


def _frames(cell):
    """The cell's own frames (no tf listener: the tests' inputs are stamped in them)."""
    from app.ros.frames import CellFrames

    return CellFrames.of(cell.robot, tf=False)


def _scenario(path, script):
    path.write_text("name: ros\nseed: 1\noperator: {hand: right, pointing: exact}\nuntil: 30\nexpect: []\nscript:"
                    + script)  # fmt: skip
    return path


def _start(env, *args):
    return subprocess.Popen([sys.executable, "-m", "app", "ros", *args], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip


def _heard(said, wanted, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if any(wanted in line for line in said):
            return True
        time.sleep(0.1)
    return False


@pytest.fixture(scope="session")
def roscore():
    """A real roscore on a free port for the whole session's ROS tests (``ROS_HOME`` in
    ``.venv``), this process a node on it (one master: rospy inits once a process); the
    environment the nodes need is returned."""
    import rospy

    port = _free_port()
    env = {**os.environ, "ROS_MASTER_URI": f"http://localhost:{port}", "ROS_HOME": str(ROOT / ".venv" / "ros-home")}
    core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.environ.update({"ROS_MASTER_URI": env["ROS_MASTER_URI"], "ROS_HOME": env["ROS_HOME"]})
    import rosgraph

    deadline = time.monotonic() + 30
    while not rosgraph.is_master_online():
        assert time.monotonic() < deadline, "roscore did not come up"
        time.sleep(0.2)
    rospy.init_node("cell_tests", anonymous=True, disable_signals=True)
    yield env
    rospy.signal_shutdown("tests done")
    core.terminate()
    core.wait(timeout=30)
