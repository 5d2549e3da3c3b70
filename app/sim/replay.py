"""Reading a session recording back, and replaying its decisions.

:func:`read_recording` loads an MCAP file written by :class:`~app.runtime.recording.SessionRecorder`.
:func:`replay` re-runs the decision layer (the same builder as every session) on simulated
time on the recorded inputs: at each recorded input's time it is given again (transcripts
parsed again, gesture points, the operator, detections), the robot port answers the tree
from the recorded answers (:class:`ReplayedRobot`), and at each recorded tick the tree ticks
and every node's status and the lines said are compared with the recording. What differs
is a :class:`Difference`; none on unchanged code.

Limits: the snap servers run in the process (a ROS session's snap nodes are replayed by the
same strategies). A live run's inputs enter between ticks and each tick reads one time (see
:mod:`app.runtime.recording`), so a live run replays as exactly as a simulated one; what the
live run judged from the wall clock outside the tree (the robot not answering) is in the
robot's recorded answers, never judged again.
"""

from __future__ import annotations

import functools
import json
import struct
import sys
from collections import Counter, deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.cell import CellConfig
from app.errors import InputError
from app.runtime.assembly import assemble, assemble_front
from app.runtime.observation import TickRecord
from app.runtime.recording import FORMAT, detection_from, gesture_from
from skills.clock import ManualClock
from skills.events import EventLog
from skills.robot import RobotFailure, RobotState, SkillStatus
from skills.snap.goal import SnapResult
from skills.speaker import ConsoleVoice

Vec3 = tuple[float, float, float]


class RecordingError(InputError):
    """The file is not a readable session recording (one line naming it)."""


@dataclass
class Recording:
    """A session recording, read: ``session`` (its metadata), ``files`` (attachment name ->
    bytes), ``messages`` ((topic, message) in the order written), ``counts`` per topic and
    ``schemas`` (topic -> schema name)."""

    path: Path
    session: dict[str, str]
    files: dict[str, bytes]
    messages: list[tuple[str, dict[str, Any]]]
    schemas: dict[str, str]

    @functools.cached_property
    def counts(self) -> dict[str, int]:
        return dict(Counter(topic for topic, _ in self.messages))

    def of(self, topic: str) -> Iterator[dict[str, Any]]:
        return (m for t, m in self.messages if t == topic)

    @property
    def duration(self) -> float:
        return max((m.get("t", 0.0) for _, m in self.messages), default=0.0)


def read_recording(path: str | Path) -> Recording:
    """The recording in ``path``, read from its start, record by record (an MCAP file is a
    stream: its summary adds nothing a replay needs). One that a session never closed
    (killed, a full disk) is read up to its last whole chunk, and that is said on stderr.

    Raises:
        RecordingError: naming the file (missing, not MCAP, not a session recording).
    """
    from mcap.exceptions import McapError
    from mcap.records import Attachment, Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    path = Path(path)
    session: dict[str, str] = {}
    files: dict[str, bytes] = {}
    rows: list[tuple[int, str, dict[str, Any]]] = []
    names: dict[int, str] = {}
    topics: dict[int, tuple[str, int]] = {}
    cut: BaseException | None = None
    try:
        with path.open("rb") as f:
            try:
                for record in StreamReader(f).records:
                    if isinstance(record, Schema):
                        names[record.id] = record.name
                    elif isinstance(record, Channel):
                        topics[record.id] = (record.topic, record.schema_id)
                    elif isinstance(record, Message) and record.channel_id in topics:
                        rows.append((record.sequence, topics[record.channel_id][0], json.loads(record.data)))
                    elif isinstance(record, Metadata) and record.name == "session":
                        session = dict(record.metadata)
                    elif isinstance(record, Attachment):
                        files[record.name] = bytes(record.data)
            except (McapError, ValueError, KeyError, EOFError, AssertionError, struct.error) as e:
                cut = e  # not MCAP, or a file its session never closed
    except OSError as e:
        raise RecordingError(f"{path}: not readable ({e.strerror})") from e
    if cut is not None and not session:
        raise RecordingError(f"{path}: not an MCAP recording ({type(cut).__name__}: {cut})") from cut
    if session.get("format") != FORMAT:
        raise RecordingError(f"{path}: not a session recording of this project (metadata 'session' with "
                             f"format {FORMAT} expected)")  # fmt: skip
    if cut is not None:
        print(f"{path}: the recording ends early (its session did not close it); read up to its last whole "
              f"chunk: {len(rows)} messages", file=sys.stderr)  # fmt: skip
    rows.sort(key=lambda r: r[0])
    schemas = {topic: names.get(schema_id, "") for topic, schema_id in topics.values()}
    return Recording(path, session, files, [(t, m) for _, t, m in rows], schemas)


def cell_of(recording: Recording, cell_path: str | None = None) -> CellConfig:
    """The cell the session ran on: ``cell_path`` when given, else the recorded cell file's
    text (read as if at its recorded path, so paths in it resolve as they did); a scenario's
    world (objects, areas) on top, from the recorded scenario file.

    Raises:
        ConfigError: ``cell_path`` does not load (named).
        RecordingError: the cell or scenario recorded in the file does not load with this
            code (which file, and what it says).
    """
    from modalities.schema import ConfigError

    if cell_path is not None:
        return _loaded(recording, cell_path)
    try:
        return _loaded(recording, None)
    except (ConfigError, UnicodeDecodeError) as e:
        raise RecordingError(f"{recording.path}: the cell it was recorded on does not load here ({e}); "
                             "replay it on another with --cell") from e  # fmt: skip


def _loaded(recording: Recording, cell_path: str | None) -> CellConfig:
    """The cell (``cell_path``, else the recorded text) with the recorded scenario's world."""
    from app.sim.scenario import load_scenario

    recorded = recording.session.get("cell", "cell.yaml")
    text = None if cell_path else recording.files.get("cell.yaml", b"").decode("utf-8")
    cell_file = cell_path or recorded
    if "scenario.yaml" in recording.files:
        scenario = recording.session.get("scenario", "scenario.yaml")
        return load_scenario(scenario, text=recording.files["scenario.yaml"].decode("utf-8"),
                             cell_file=(cell_file, text)).cell  # fmt: skip
    return CellConfig.load(cell_file, text=text)


@dataclass(frozen=True)
class Difference:
    """A decision that differs: at ``tick`` (time ``t``), ``node`` (its path; ``robot`` for a
    call on the robot port, None for the lines said alone) was ``recorded`` and is
    ``replayed``; ``said``: the lines said at that tick, recorded and replayed."""

    tick: int
    t: float
    node: str | None
    recorded: str
    replayed: str
    said: dict[str, list[str]]

    def as_dict(self) -> dict[str, Any]:
        return {"tick": self.tick, "t": self.t, "node": self.node, "recorded": self.recorded,
                "replayed": self.replayed, "said": self.said}  # fmt: skip


@dataclass
class ReplayResult:
    ticks: int = 0
    differences: list[Difference] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"ticks": self.ticks, "differences": [d.as_dict() for d in self.differences]}


class ReplayedRobot:
    """The robot port answering from a recording: each call takes the next recorded answer
    (status, failure, state) when it is the same call on the same target; another call is a
    difference (told to ``mismatch``) and is answered ``FAILED`` / not answering."""

    def __init__(self, mismatch: Callable[[str, str], None]) -> None:
        self.recorded: deque[dict[str, Any]] = deque()
        self.mismatch = mismatch
        self._state = RobotState(busy=False, holding=None)
        self._failure: RobotFailure | None = None

    def feed(self, message: dict[str, Any]) -> None:
        if message["call"] == "init":
            self._take(message)
        else:
            self.recorded.append(message)

    def _take(self, m: dict[str, Any]) -> None:
        self._failure = RobotFailure[m["failure"]] if m["failure"] else None
        self._state = RobotState(**m["state"])

    def _answer(self, call: str, target: str) -> SkillStatus:
        m = self.recorded[0] if self.recorded else None
        if m is None or m["call"] != call or _target(m["call"], m["target"]) != target:
            was = "nothing" if m is None else f"{m['call']} {_target(m['call'], m['target'])}".strip()
            self.mismatch(was, f"{call} {target}".strip())
            self._failure = RobotFailure.NOT_ANSWERING
            return SkillStatus.FAILED
        self.recorded.popleft()
        self._take(m)
        return SkillStatus(m["status"]) if m["status"] else SkillStatus.RUNNING

    def pick(self, target: SnapResult) -> None:
        self._answer("pick", target.target_id)

    def place(self, p_workplane: Vec3, area_id: str | None = None) -> None:
        self._answer("place", _target("place", {"p_workplane": list(p_workplane), "area": area_id}))

    def give(self, target: SnapResult | None = None) -> None:
        self._answer("give", target.target_id if target is not None else "")

    def stop(self) -> None:
        self._answer("stop", "")

    def poll(self) -> SkillStatus:
        return self._answer("poll", "")

    @property
    def failure(self) -> RobotFailure | None:
        return self._failure

    @property
    def state(self) -> RobotState:
        return self._state


def _target(call: str, target: Any) -> str:
    """A call's target in words: an instance id, or a place's area (or spot, to the mm)."""
    if call == "place" and isinstance(target, dict):
        if target.get("area"):
            return str(target["area"])
        return "at " + ",".join(f"{v:.3f}" for v in target["p_workplane"])
    if isinstance(target, dict):
        return str(target.get("target_id", ""))
    return ""


def replay(
    recording: Recording, cell: CellConfig, sinks: list[Callable[[TickRecord], None]] | None = None
) -> ReplayResult:
    """Re-runs the decision layer on ``recording``'s inputs on simulated time (see the module).
    ``sinks`` see each replayed tick (the viewer)."""
    result = ReplayResult()
    clock = ManualClock()
    events = EventLog(clock)
    front = assemble_front(cell, clock, events)
    inputs, hearing = front.inputs, front.hearing
    tick_now = {"tick": 0}
    robot_mismatches: list[tuple[str, str]] = []
    robot = ReplayedRobot(lambda was, now: robot_mismatches.append((was, now)))
    assembled = assemble(front, robot=robot, voice=ConsoleVoice(clock))
    tree, speaker = assembled.tree, assembled.speaker
    replayed: list[TickRecord] = []
    assembled.observer.sinks.extend([replayed.append, *(sinks or [])])
    recorded: dict[str, str] = {}
    structure = next(recording.of("/tree/structure"), None)
    if structure is not None:
        recorded = {n["path"]: "INVALID" for n in structure["nodes"]}
    for topic, m in recording.messages:
        clock.now = max(clock.now, float(m.get("t", clock.now)))
        if topic == "/inputs/heard":
            hearing.hear(m["text"], m["confidence"], m.get("at"))
        elif topic == "/inputs/gesture":
            inputs.add_gesture(gesture_from(m))
        elif topic == "/inputs/operator":
            inputs.set_operator(m["person_id"])
        elif topic == "/inputs/detections":
            inputs.set_detections([detection_from(d) for d in m["detections"]], m.get("stamp"))
        elif topic == "/robot":
            robot.feed(m)
        elif topic == "/tree/tick":
            tick_now["tick"] = m["tick"]
            robot_mismatches.clear()
            tree.tick()
            speaker.poll()
            record = replayed.pop()
            for path, status, _ in m["changes"]:
                recorded[path] = status
            result.ticks += 1
            result.differences += _compare(m, recorded, record, robot_mismatches)
    return result


def _compare(m: dict[str, Any], recorded: dict[str, str], record: TickRecord,
             robot: list[tuple[str, str]]) -> list[Difference]:  # fmt: skip
    said = {"recorded": list(m["said"]), "replayed": list(record.said)}
    now = {n["path"]: n["status"] for n in record.nodes}
    out = [Difference(m["tick"], m["t"], "robot", was, instead, said) for was, instead in robot]
    for path in [*recorded, *(p for p in now if p not in recorded)]:
        was, instead = recorded.get(path, "absent"), now.get(path, "absent")
        if was != instead and {was, instead} != {"absent", "INVALID"}:  # a node that is not there never ran
            out.append(Difference(m["tick"], m["t"], path, was, instead, said))
    if not out and said["recorded"] != said["replayed"]:
        out.append(Difference(m["tick"], m["t"], None, "; ".join(said["recorded"]), "; ".join(said["replayed"]), said))
    return out
