"""Starting a node in any order, and surviving a roscore restart.

:func:`init_node` waits for the ROS master (bounded, said once) before ``rospy.init_node``,
and watches it afterwards: rospy never registers again with a restarted master, so a node
whose master came back with another ``/run_id`` ends with ``RESTART_EXIT`` for its
supervisor (roslaunch's ``respawn``, compose's ``restart``) to start it again, registered.
A node told to end (SIGINT, SIGTERM, a restarted master) has ended ``SHUTDOWN_GRACE_S`` later,
whatever its threads wait for; it prints every thread's stack on stderr on ``SIGUSR1`` (``kill
-USR1 PID``) and before such a forced end: what it was waiting for.
"""

from __future__ import annotations

import faulthandler
import http.client
import os
import signal
import sys
import threading
import time
import xmlrpc.client
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import rosgraph
import rospy

from app.errors import InputError

WAIT_S = 60.0  # how long a node waits for the master and for the nodes it needs (``ros --wait``)
WATCH_EVERY_S = 1.0
RESTART_EXIT = 75  # sysexits' EX_TEMPFAIL: start me again
SHUTDOWN_GRACE_S = 10.0  # a node told to end has ended by then, whatever its threads wait for
restarted = threading.Event()  # set when this node's master restarted
refused: list[int] = []  # the exit code of a node that ended on bad input after it had started (2)


class NativeWork:
    """What a node's callbacks do in native code (a model's inference on a frame): it must
    not be under way when the process exits, or the library's threads abort it ("terminate
    called without an active exception", -6: the gesturing node, once in 25 master restarts).
    :meth:`work` runs one piece (and says whether to: not once the node ends), :meth:`close`
    waits for the one under way."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._closed = False

    @contextmanager
    def work(self) -> Iterator[bool]:
        with self._lock:
            yield not self._closed and not ending()

    def close(self, within_s: float) -> bool:
        """No more work; True once the piece under way (if any) has ended, False when it
        has not ``within_s`` seconds later."""
        self._closed = True
        if self._lock.acquire(timeout=within_s):
            self._lock.release()
            return True
        return False


def ending() -> bool:
    """Whether rospy is shutting down (``rospy.is_shutdown()`` turns true only after the
    shutdown hooks ran, while the node's threads still publish)."""
    return bool(rospy.core.is_shutdown_requested())


@contextmanager
def quiet_on_shutdown() -> Iterator[None]:
    """A publish to a topic rospy closed as it shuts down (a race no node can avoid) ends what
    runs here quietly; the same error while rospy runs is raised."""
    try:
        yield
    except rospy.ROSException:
        if not ending():
            raise


def subscribe(topic: str, msg_type: Any, callback: Callable[[Any], None], **kwargs: Any) -> rospy.Subscriber:
    """``rospy.Subscriber(topic, msg_type, callback, **kwargs)`` whose callback ends quietly
    when it publishes to a topic rospy closed as it shuts down (rospy logs any other error of
    a callback, with its traceback, as it always does). Every subscription of the cell's nodes
    goes through here: a callback that answers (the simulated operator speaking, the camera
    node publishing detections) races the shutdown like any thread."""

    def quietly(msg: Any) -> None:
        with quiet_on_shutdown():
            callback(msg)

    return rospy.Subscriber(topic, msg_type, quietly, **kwargs)


def _shutdown_races_are_quiet(args: threading.ExceptHookArgs) -> None:
    """A thread's uncaught error, printed as Python does, except a publish to a topic rospy
    closed while it shuts down: actionlib's own threads (its status timer, its goal loop) race
    the shutdown too, and that is part of ending, not a crash."""
    if isinstance(args.exc_value, rospy.ROSException) and ending():
        return
    sys.__excepthook__(args.exc_type, args.exc_value, args.exc_traceback)  # type: ignore[arg-type]


def end_on_error(reason: str, code: int = 2) -> None:
    """A node that started and then found its input wrong (an :class:`InputError`) ends: rospy
    shuts down, so that its threads let the process exit, with ``code`` even where its
    watchdog has to end it."""
    refused.append(code)
    if rospy.core.is_initialized():
        rospy.signal_shutdown(reason)


class MasterUnavailableError(InputError):
    """No ROS master answered in time."""


ASK_MASTER_S = 3.0  # a master that has not answered by then is not there


class _Bounded(xmlrpc.client.Transport):
    """XML-RPC over HTTP that gives up after ``ASK_MASTER_S``: rosgraph's proxy waits for ever,
    and a master being stopped can take a request and never answer it (the watch then hung,
    and its node never ended)."""

    def make_connection(self, host: Any) -> http.client.HTTPConnection:
        connection = super().make_connection(host)
        connection.timeout = ASK_MASTER_S
        return connection


def _run_id(uri: str | None = None) -> str | None:
    """The master's ``/run_id`` (the one at ``uri``, default ``ROS_MASTER_URI``), or None when
    it does not answer within ``ASK_MASTER_S``."""
    try:
        proxy = xmlrpc.client.ServerProxy(uri or rosgraph.get_master_uri(), transport=_Bounded())
        reply: Any = proxy.getParam("/pointing_cell_watch", "/run_id")  # [code, message, value]
        code, _message, value = reply
    except Exception:  # a refused connection, no answer, a master shutting down: not there
        return None
    return str(value) if code == 1 else None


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
    threading.excepthook = _shutdown_races_are_quiet
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # what a hung node is doing, on stderr
    rospy.on_shutdown(lambda: _end_within(name, SHUTDOWN_GRACE_S))
    threading.Thread(target=_watch, args=(name, run_id), name="master-watch", daemon=True).start()


def _end_within(name: str, grace_s: float) -> None:
    """A shutdown hook: the process ends ``grace_s`` after rospy's shutdown even when one of
    its threads never returns (rospy's queued publisher threads wait without a timeout); the
    threads still running are printed on stderr first. What shuts down in time (the robot
    stopped, the main loop ended) is not cut short."""

    def watchdog() -> None:
        time.sleep(grace_s)
        print(f"{name}: still running {grace_s:g} s after shutdown; ending now. Its threads:", file=sys.stderr,
              flush=True)  # fmt: skip
        faulthandler.dump_traceback(file=sys.stderr, all_threads=True)
        sys.stderr.flush()
        os._exit(refused[0] if refused else RESTART_EXIT if restarted.is_set() else 0)

    threading.Thread(target=watchdog, name="shutdown-watchdog", daemon=True).start()


def _watch(name: str, run_id: str) -> None:
    """Ends the process when the master restarted (another ``/run_id``)."""
    while not rospy.is_shutdown():
        time.sleep(WATCH_EVERY_S)
        now = _run_id()
        if now is not None and now != run_id:
            rospy.logwarn(f"{name}: the ROS master restarted; ending (rospy never registers again by itself)")
            restarted.set()
            rospy.signal_shutdown("the ROS master restarted")  # main returns RESTART_EXIT (or _end_within ends it)
            return
