"""Figures of the cell on a real roscore (``python -m app bench ros-restarts|ros-stop``).

- ``ros-restarts``: a cell (sim_cell, snap, decision on a scenario; the simulated robot, the
  gesturing node on the sample folder and the speech node on a WAV file in a namespace of their
  own) is brought up, its master restarted mid-scenario, ``runs`` times: each node's exit code,
  how long they took to end, and any traceback.
- ``ros-stop``: a scenario of ``runs`` commands, each stopped while the robot picks: the time
  from the "stop" transcript on the wire to the robot's cancel request, as seen by one
  subscriber (median and max).
"""

from __future__ import annotations

import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent.parent
SCENARIO_HEAD = "name: ros bench\nseed: 1\noperator: {hand: right, pointing: exact}\nexpect: []\n"
PICK_THEN_PLACE = """script:
- {at: 0.0, say: pick}
- {at: 0.5, point: bb1, for: 2.0}
- {at: 7.0, say: place}
- {at: 7.5, point: right_area, for: 2.0}
until: 30.0
"""
CYCLE_S = 6.0  # a stop cycle: "pick the screwdriver" (or the cover), "stop" STOP_AFTER_S later, the next cycle
STOP_AFTER_S = 0.5
# The stop bench's world: two objects 30 cm apart, picked in turn, so that every pick begins with
# a long move and every stop comes while the arm moves, never once it holds what it picked (a
# stopped pick that had closed the fingers holds the object, and the next pick of it would only
# ask where to put it first).
STOP_WORLD = """world:
  objects:
  - {id: sd1, class: screwdriver, at: [0.25, 0.30]}
  - {id: cv1, class: cover, at: [0.55, 0.30]}
"""


def free_port() -> int:
    """A TCP port nobody listens on now (for a roscore of one's own)."""
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return int(s.getsockname()[1])


class Master:
    """A roscore on a free port, started and restarted."""

    def __init__(self) -> None:
        port = free_port()
        home = ROOT / ".venv" / "ros-home"
        self.env = {**os.environ, "ROS_MASTER_URI": f"http://localhost:{port}", "ROS_HOME": str(home)}
        self.port = port
        self.core: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        import rosgraph

        self.core = subprocess.Popen(["roscore", "-p", str(self.port)], env=self.env, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)  # fmt: skip
        deadline = time.monotonic() + 30
        while not rosgraph.is_master_online(master_uri=self.env["ROS_MASTER_URI"]):
            if time.monotonic() > deadline:
                raise RuntimeError("roscore did not come up in 30 s")
            time.sleep(0.2)

    def stop(self) -> None:
        if self.core is not None:
            self.core.send_signal(signal.SIGINT)
            self.core.wait(timeout=30)
            self.core = None

    def node(self, *args: str, namespace: str = "") -> subprocess.Popen[str]:
        """``python -m app ros ARGS`` on this master (stderr kept for reading)."""
        env = {**self.env, **({"ROS_NAMESPACE": namespace} if namespace else {})}
        return subprocess.Popen([sys.executable, "-m", "app", "ros", *args], cwd=ROOT, env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip

    def registered(self, *names: str) -> bool:
        """Whether every one of ``names`` is registered as a publisher with this master."""
        import rosgraph

        try:
            publishers = rosgraph.Master("/ros_bench", master_uri=self.env["ROS_MASTER_URI"]).getSystemState()[0]
        except Exception:  # the master not answering yet
            return False
        up = {n for _, nodes in publishers for n in nodes}
        return all(n in up for n in names)


def _scenario(folder: Path, script: str) -> str:
    path = folder / "scenario.yaml"
    path.write_text(SCENARIO_HEAD + script)
    return str(path)


def restarts(runs: int, progress: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    """``runs`` master restarts, each in the middle of a scenario; per run each node's exit code."""
    samples = ROOT / "config" / "samples"
    wav = samples / "voice" / "pick_the_big_bolt.wav"
    master = Master()
    master.start()
    out: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        scenario = _scenario(Path(tmp), PICK_THEN_PLACE)
        try:
            for run in range(1, runs + 1):
                nodes = {
                    "sim_cell": master.node("sim_cell", "--scenario", scenario),
                    "snap": master.node("snap", "--scenario", scenario),
                    "decision": master.node("decision", "--scenario", scenario),
                    "robot": master.node("robot", namespace="spare"),
                    "gesture": master.node("gesture", "--workplane", str(samples / "workplane.yaml"),
                                           "--camera", f"folder:{samples / 'session'}", "--loop", namespace="spare"),
                }  # fmt: skip
                nodes["speech"] = master.node("speech", "--wav", str(wav), namespace="spare")
                names = [
                    "/sim_cell",
                    "/snap",
                    "/decision",
                    "/spare/sim_robot",
                    "/spare/gesture_pointer",
                    "/spare/speech",
                ]
                deadline = time.monotonic() + 120
                while not master.registered(*names):
                    if time.monotonic() > deadline or any(n.poll() is not None for n in nodes.values()):
                        ended = {k: (n.poll(), str(n.stderr.read() if n.stderr else "")[-600:])
                                 for k, n in nodes.items() if n.poll() is not None}  # fmt: skip
                        raise RuntimeError(f"run {run}: the nodes did not come up: {ended}")
                    time.sleep(0.3)
                time.sleep(3.0)  # the scenario under way: a pick running
                restarted = time.monotonic()
                master.stop()
                master.start()
                codes = {name: node.wait(timeout=90) for name, node in nodes.items()}
                ended_s = time.monotonic() - restarted
                errors = {name: str(node.stderr.read() if node.stderr else "") for name, node in nodes.items()}
                crashed = sorted(name for name, e in errors.items() if "Traceback" in e or codes[name] < 0)
                for name in crashed:
                    progress(f"run {run}: {name} ended with {codes[name]}: {errors[name][-1500:]}")
                out.append({"run": run, "codes": codes, "ended_s": round(ended_s, 2), "tracebacks": crashed})
                progress(f"run {run}: {codes}, all ended {ended_s:.1f} s after the restart"
                         + (f"; tracebacks in {crashed}" if crashed else ""))  # fmt: skip
        finally:
            master.stop()
    return {"runs": out, "clean": all(not r["tracebacks"] for r in out)}


def stop_latency(runs: int, progress: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    """``runs`` picks, each stopped mid-motion: the time from the "stop" transcript to the
    robot's cancel request, both received by this process (seconds)."""
    import rospy
    from actionlib_msgs.msg import GoalID
    from pointing_cell_msgs.msg import Transcript

    master = Master()
    master.start()
    os.environ.update({"ROS_MASTER_URI": master.env["ROS_MASTER_URI"], "ROS_HOME": master.env["ROS_HOME"]})
    # each stop at another moment of the decision node's 0.1 s tick (a stop just after a tick waits for the next)
    lines = [f"- {{at: {i * CYCLE_S + dt:.3f}, say: {said}}}\n" for i in range(runs)
             for dt, said in ((0.0, f"pick the {('screwdriver', 'cover')[i % 2]}"),
                              (STOP_AFTER_S + (i * 0.037) % 0.1, "stop"))]  # fmt: skip
    script = STOP_WORLD + "script:\n" + "".join(lines) + f"until: {runs * CYCLE_S + 5:.1f}\n"
    latencies: list[float] = []
    stops: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        scenario = _scenario(Path(tmp), script)
        rospy.init_node("ros_bench", anonymous=True, disable_signals=True)

        def heard(msg: Transcript) -> None:
            if msg.text == "stop":
                stops.append(time.monotonic())

        paired = [0]  # how many stops have had their cancel

        def cancelled(_msg: GoalID) -> None:
            if stops and paired[0] != len(stops):  # the first cancel after the latest stop
                paired[0] = len(stops)
                latencies.append(time.monotonic() - stops[-1])
                progress(f"stop {len(stops)}: cancel {latencies[-1] * 1000:.0f} ms after the transcript")

        subs = [rospy.Subscriber("speech/transcript", Transcript, heard, queue_size=10),
                rospy.Subscriber("pick_action_server/cancel", GoalID, cancelled, queue_size=10)]  # fmt: skip
        nodes = [master.node("snap", "--scenario", scenario), master.node("decision", "--scenario", scenario),
                 master.node("sim_cell", "--scenario", scenario)]  # fmt: skip
        try:
            deadline = time.monotonic() + 120 + runs * CYCLE_S
            while time.monotonic() < deadline and all(n.poll() is None for n in nodes):
                if len(stops) == runs and time.monotonic() - stops[-1] > 3.0:
                    break
                time.sleep(0.2)
        finally:
            for sub in subs:
                sub.unregister()
            for node in nodes:
                node.terminate()
            for node in nodes:
                node.wait(timeout=60)
            rospy.signal_shutdown("bench done")
            master.stop()
    ms = [round(v * 1000, 1) for v in latencies]
    return {"stops": len(stops), "cancelled": len(ms), "median_ms": statistics.median(ms) if ms else None,
            "max_ms": max(ms) if ms else None, "latencies_ms": ms}  # fmt: skip
