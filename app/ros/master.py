"""Starting a node in any order, and surviving a roscore restart.

:func:`init_node` waits for the ROS master (bounded, said once) before ``rospy.init_node``,
and watches it afterwards: rospy never registers again with a restarted master, so a node
whose master came back with another ``/run_id`` ends with ``RESTART_EXIT`` for its
supervisor (roslaunch's ``respawn``, compose's ``restart``) to start it again, registered.
"""

from __future__ import annotations

import os
import sys
import threading
import time

import rosgraph
import rospy

from app.cli.errors import InputError

WAIT_S = 60.0  # how long a node waits for the master and for the nodes it needs (``ros --wait``)
WATCH_EVERY_S = 1.0
RESTART_EXIT = 75  # sysexits' EX_TEMPFAIL: start me again
restarted = threading.Event()  # set when this node's master restarted


class MasterUnavailableError(InputError):
    """No ROS master answered in time."""


def _run_id() -> str | None:
    """The master's ``/run_id``, or None when it does not answer."""
    try:
        return str(rosgraph.Master("/pointing_cell_watch").getParam("/run_id"))
    except Exception:  # a refused connection, a master shutting down: not there
        return None


def init_node(name: str, wait_s: float | None = None, **kwargs: object) -> None:
    """``rospy.init_node(name)`` once a master answers (at most ``wait_s`` seconds, default
    ``WAIT_S``).

    Raises:
        MasterUnavailableError: none answered (one line: where it was looked for).
    """
    wait_s = WAIT_S if wait_s is None else wait_s
    uri = rosgraph.get_master_uri()
    deadline = time.monotonic() + wait_s
    run_id = _run_id()
    if run_id is None:
        print(f"{name}: waiting up to {wait_s:.0f} s for the ROS master at {uri} ...", file=sys.stderr, flush=True)
    while run_id is None:
        if time.monotonic() > deadline:
            raise MasterUnavailableError(f"ROS master {uri}: no answer in {wait_s:.0f} s (is roscore running? "
                                    "ROS_MASTER_URI says where)")  # fmt: skip
        time.sleep(0.5)
        run_id = _run_id()
    rospy.init_node(name, **kwargs)
    threading.Thread(target=_watch, args=(name, run_id), name="master-watch", daemon=True).start()


def _watch(name: str, run_id: str) -> None:
    """Ends the process when the master restarted (another ``/run_id``)."""
    while not rospy.is_shutdown():
        time.sleep(WATCH_EVERY_S)
        now = _run_id()
        if now is not None and now != run_id:
            rospy.logwarn(f"{name}: the ROS master restarted; ending so that this node starts again, registered")
            restarted.set()
            rospy.signal_shutdown("the ROS master restarted")  # the node's main returns RESTART_EXIT
            time.sleep(10.0)  # what shuts down (a robot stopped) gets its time; a main that hangs does not
            os._exit(RESTART_EXIT)
