"""Session recordings: one MCAP file per session (``--record FILE.mcap``), written with the
``mcap`` package, JSON-encoded, that opens in Foxglove with no plug-in.

Channels (the schema in brackets; ``pointing_cell.*`` are plain JSON schemas, the others
Foxglove's, see :mod:`app.runtime.foxglove`):

- ``/inputs/heard`` [pointing_cell.Heard]: each transcript as the recogniser gave it (``text``,
  ``confidence``, ``at``: when it was heard), before parsing: a replay parses it again.
- ``/inputs/gesture`` [pointing_cell.GesturePoint]: every person's gesture points, per arm.
- ``/inputs/operator`` [pointing_cell.Operator]: who the operator is, on each change.
- ``/inputs/detections`` [pointing_cell.Detections]: each detector run (``detections``, and
  ``stamp``: its frame's, null when it was not given).
- ``/robot`` [pointing_cell.RobotCall]: every call the tree made on the robot port (``pick``,
  ``place``, ``give``, ``stop``, ``poll``) with its answer (status, failure, state).
- ``/tree/structure`` [pointing_cell.TreeStructure]: the tree's nodes (path, name, kind,
  memory, parent), once at the first tick.
- ``/tree/tick`` [pointing_cell.Tick]: each tick: the nodes whose status or feedback changed
  (``changes``: [path, status, feedback]), the paths that ran, the lines said, the blackboard
  keys that changed.
- ``/events`` [foxglove.Log]: the event log (heard, said, decision, snap, skill, error ...),
  each event in words, as the demo prints it (``heard "pick the big bolt"``).
- ``/events/fields`` [pointing_cell.Event]: the same events with their fields as JSON.
- ``/workplane/scene`` [foxglove.SceneUpdate]: the workplane map, whenever it changed.
- ``/camera/image`` [foxglove.CompressedImage]: camera runs, JPEG at ``--record-images`` Hz.
- ``/camera/annotations`` [foxglove.ImageAnnotations]: on each image kept, what perception saw
  in it (skeletons, rays, hits and their labels: the projection picture's own shapes).

Every message carries ``t``, the session clock in seconds; its log time is the same time on
the wall clock, in nanoseconds: ``epoch_ns + t * 1e9``, where ``epoch_ns`` (in the ``session``
metadata) is when the session clock read 0: the wall-clock time for a live run, and for a
simulated session (demo, scenario) the fixed ``SIMULATED_EPOCH`` (2026-01-01 00:00:00 UTC),
so that Foxglove's timeline shows a date, not 1970, and a replay (which reads ``t``) stays
exact. Messages are written in the order things happened (one lock), which is the
order a replay feeds them back. A live cell lets inputs in between ticks
(:class:`~app.runtime.gate.InputGate`) and ticks at one time (:class:`~app.runtime.tick.TickClock`),
so each input lies between the tick that did not see it and the one that did, and each
tick's ``t`` (and its robot calls') is the time every node of it read. Attachments:
``cell.yaml`` (and ``scenario.yaml``), the files the session was started with; metadata
``session``: what ran, where those files were.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any, BinaryIO

from mcap.writer import Writer

from app.runtime.foxglove import SCHEMAS, image_annotations, image_message, log_message, scene_update
from app.runtime.observation import SessionObserver, TickRecord, jsonable
from modalities.detection import Detection
from modalities.refinery import GesturePoint
from skills.clock import Clock
from skills.events import Event
from skills.hearing import Hearing
from skills.robot import RobotFailure, RobotPort, RobotState, SkillStatus
from skills.snap.goal import SnapResult
from skills.snap.inputs import SnapInputs

Vec3 = tuple[float, float, float]
FORMAT = "pointing-cell-session/2"  # 2: detections and robot targets in the workplane frame
SIMULATED_EPOCH = "2026-01-01T00:00:00Z"  # a simulated session's clock 0 on the recording's timeline
SIMULATED_EPOCH_NS = 1_767_225_600_000_000_000
CHUNK_BYTES = 256 * 1024  # a session killed before it closes its file loses at most its last chunk

_NUM = {"type": "number"}
_STR = {"type": "string"}
_ANY: dict[str, Any] = {}
_PLAIN: dict[str, dict[str, Any]] = {
    "pointing_cell.Heard": {"t": _NUM, "text": _STR, "confidence": {"type": ["number", "null"]}, "at": _NUM},
    "pointing_cell.GesturePoint": {"t": _NUM, "person_id": {"type": "integer"}, "arm": _STR, "stamp": _NUM,
                                   "p_workplane": {"type": "array"}, "p_camera": {"type": "array"},
                                   "p_base": {"type": ["array", "null"]}, "hits_workplane": {"type": "array"}},
    "pointing_cell.Operator": {"t": _NUM, "person_id": {"type": ["integer", "null"]}},
    "pointing_cell.Detections": {"t": _NUM, "detections": {"type": "array"}, "stamp": {"type": ["number", "null"]}},
    "pointing_cell.RobotCall": {"t": _NUM, "call": _STR, "target": _ANY, "status": _STR,
                                "failure": {"type": ["string", "null"]}, "state": {"type": "object"}},
    "pointing_cell.TreeStructure": {"t": _NUM, "nodes": {"type": "array"}},
    "pointing_cell.Tick": {"t": _NUM, "tick": {"type": "integer"}, "changes": {"type": "array"},
                           "ran": {"type": "array"}, "said": {"type": "array"}, "blackboard": {"type": "object"}},
    "pointing_cell.Event": {"t": _NUM, "kind": _STR, "fields": {"type": "object"}},
}  # fmt: skip
TOPICS = {
    "/inputs/heard": "pointing_cell.Heard",
    "/inputs/gesture": "pointing_cell.GesturePoint",
    "/inputs/operator": "pointing_cell.Operator",
    "/inputs/detections": "pointing_cell.Detections",
    "/robot": "pointing_cell.RobotCall",
    "/tree/structure": "pointing_cell.TreeStructure",
    "/tree/tick": "pointing_cell.Tick",
    "/events": "foxglove.Log",
    "/events/fields": "pointing_cell.Event",
    "/workplane/scene": "foxglove.SceneUpdate",
    "/camera/image": "foxglove.CompressedImage",
    "/camera/annotations": "foxglove.ImageAnnotations",
}


def schema_of(name: str) -> dict[str, Any]:
    if name in SCHEMAS:
        return SCHEMAS[name]
    return {"title": name, "type": "object", "properties": _PLAIN[name]}


def live_epoch_ns(clock: Clock) -> int:
    """When ``clock`` (a live session's, seconds) read 0, on the wall clock (ns since 1970)."""
    return time.time_ns() - round(clock() * 1e9)


class SessionRecorder:
    """Writes one session to ``path`` (an ``.mcap`` file), from the taps it is given:
    :meth:`heard` (a :class:`~skills.hearing.Hearing` tap), :meth:`input` (a
    :class:`~skills.snap.inputs.SnapInputs` tap), :meth:`robot` (wraps the robot port),
    :meth:`tick` (a :class:`~app.runtime.observation.SessionObserver` sink), :meth:`event`
    and :meth:`image`. Thread-safe; :meth:`close` finishes the file.

    Args:
        clock: the session's clock (a simulated session sets its own before it starts).
        session: what ran (``kind``: scenario, demo, run; the files' paths), kept as metadata.
        files: attachment name -> path of the files the session was started with.
        images_hz: camera images kept per second (0: none).
        epoch_ns: the wall-clock time (ns since 1970) at which ``clock`` read 0; default
            ``SIMULATED_EPOCH`` (a simulated session). A live run gives :func:`live_epoch_ns`.
    """

    def __init__(self, path: str | Path, session: dict[str, str], files: dict[str, Path], images_hz: float = 0.0,
                 clock: Clock = lambda: 0.0, epoch_ns: int = SIMULATED_EPOCH_NS) -> None:  # fmt: skip
        self.path, self.clock, self.images_hz = Path(path), clock, images_hz
        self.epoch_ns = epoch_ns
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: BinaryIO = self.path.open("wb")
        self._writer = Writer(self._file, chunk_size=CHUNK_BYTES)
        self._writer.start(profile="", library="pointing-cell")
        self._lock = threading.Lock()
        self._channels: dict[str, int] = {}
        self._sequence = 0
        self._last_image = -float("inf")
        self._nodes: dict[str, tuple[str, str]] = {}  # path -> (status, feedback) at the last tick
        self._scene: Any = None
        self.counts: dict[str, int] = {}
        self._writer.add_metadata("session", {"format": FORMAT, **session, "epoch_ns": str(epoch_ns)})
        for name, file in files.items():
            self._writer.add_attachment(0, 0, name, "application/yaml", Path(file).read_bytes())
        self.closed = False

    def _channel(self, topic: str) -> int:
        if topic not in self._channels:
            name = TOPICS[topic]
            schema = self._writer.register_schema(name, "jsonschema", json.dumps(schema_of(name)).encode())
            self._channels[topic] = self._writer.register_channel(topic, "json", schema)
        return self._channels[topic]

    def write(self, topic: str, t: float, message: dict[str, Any]) -> None:
        with self._lock:
            if self.closed:
                return
            ns = self.epoch_ns + max(0, round(t * 1e9))
            self._sequence += 1
            data = json.dumps(message, separators=(",", ":")).encode()
            self._writer.add_message(self._channel(topic), ns, data, ns, self._sequence)
            self.counts[topic] = self.counts.get(topic, 0) + 1

    # --- taps -----------------------------------------------------------------------------
    def heard(self, text: str, confidence: float | None, at: float) -> None:
        t = self.clock()
        self.write("/inputs/heard", t, {"t": t, "text": text, "confidence": confidence, "at": at})

    def input(self, kind: str, value: Any) -> None:
        """A :class:`SnapInputs` write: ``gesture`` (a GesturePoint), ``operator`` (a person id
        or None) or ``detections`` (the list, and the stamp given with it)."""
        t = self.clock()
        if kind == "gesture":
            self.write("/inputs/gesture", t, {"t": t, **value._asdict()})
        elif kind == "operator":
            self.write("/inputs/operator", t, {"t": t, "person_id": value})
        else:
            found, stamp = value
            self.write("/inputs/detections", t, {"t": t, "detections": [d.__dict__ for d in found], "stamp": stamp})

    def robot(self, robot: RobotPort) -> RecordedRobot:
        """``robot``, recorded (its state now is the first ``/robot`` message, ``init``)."""
        t = self.clock()
        self.write("/robot", t, {"t": t, "call": "init", "target": None, "status": "", **robot_answer(robot)})
        return RecordedRobot(robot, self)

    def attach(self, observer: SessionObserver, inputs: SnapInputs, *hearings: Hearing) -> SessionRecorder:
        """Taps the session: the observer's ticks and events, the inputs' writes, each
        hearing's transcripts."""
        observer.sinks.append(self.tick)
        observer.event_sinks.append(self.event)
        inputs.taps.append(self.input)
        for hearing in hearings:
            hearing.taps.append(self.heard)
        return self

    def tick(self, record: TickRecord) -> None:
        if not self._nodes:
            structure = [{k: n[k] for k in ("path", "name", "kind", "memory")} | {"parent": _parent(n["path"])}
                         for n in record.nodes]  # fmt: skip
            self.write("/tree/structure", record.t, {"t": record.t, "nodes": structure})
        changes = []
        for n in record.nodes:
            now = (n["status"], n["feedback"])
            if self._nodes.get(n["path"]) != now:
                self._nodes[n["path"]] = now
                changes.append([n["path"], *now])
        ran = [n["path"] for n in record.nodes if n["ran"]]
        self.write("/tree/tick", record.t, {"t": record.t, "tick": record.tick, "changes": changes, "ran": ran,
                                            "said": record.said, "blackboard": record.blackboard})  # fmt: skip
        if record.scene != self._scene:
            self._scene = record.scene
            self.write("/workplane/scene", record.t, scene_update(record.t, record.scene, self.epoch_ns))

    def event(self, event: Event) -> None:
        self.write("/events", event.t, log_message(event, self.epoch_ns))
        self.write("/events/fields", event.t, {"t": event.t, "kind": event.kind, "fields": jsonable(event.fields)})

    def wants_image(self, t: float) -> bool:
        """Whether an image stamped ``t`` would be kept (``images_hz`` allows it)."""
        return self.images_hz > 0 and t - self._last_image >= 1.0 / self.images_hz

    def image(self, t: float, bgr: Any, frame_id: str = "camera") -> None:
        """A camera image, kept when :meth:`wants_image` (JPEG, quality 80)."""
        if not self.wants_image(t):
            return
        import cv2

        ok, jpeg = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 80])
        if ok:
            self._last_image = t
            self.write("/camera/image", t, image_message(t, jpeg.tobytes(), frame_id, self.epoch_ns))

    @property
    def last_image(self) -> float:
        """The stamp of the last image kept (-inf: none yet)."""
        return self._last_image

    def annotations(self, t: float, shapes: Any) -> None:
        """What perception saw in the image kept at ``t`` (its shapes, in the image's pixels)."""
        self.write("/camera/annotations", t, image_annotations(t, shapes, self.epoch_ns))

    def close(self) -> None:
        with self._lock:
            if self.closed:
                return
            self.closed = True
            self._writer.finish()
            self._file.close()


def _parent(path: str) -> str | None:
    return path.rsplit("/", 1)[0] if "/" in path else None


def robot_answer(robot: RobotPort) -> dict[str, Any]:
    """What the robot port says after a call: status is filled in by the caller."""
    failure = robot.failure
    return {"failure": failure.name if failure is not None else None, "state": robot.state.__dict__.copy()}


class RecordedRobot:
    """The robot port, recorded: every call goes to ``robot`` and then, with the port's answer,
    to the recording (a replay answers the tree from it)."""

    def __init__(self, robot: RobotPort, recorder: SessionRecorder) -> None:
        self.inner, self.recorder = robot, recorder

    def _record(self, call: str, target: Any, status: SkillStatus | None = None) -> None:
        t = self.recorder.clock()
        answer = {"t": t, "call": call, "target": jsonable(target, digits=12),
                  "status": status.value if status is not None else "", **robot_answer(self.inner)}  # fmt: skip
        self.recorder.write("/robot", t, answer)

    def pick(self, target: SnapResult) -> None:
        self.inner.pick(target)
        self._record("pick", target)

    def place(self, p_workplane: Vec3, area_id: str | None = None) -> None:
        self.inner.place(p_workplane, area_id)
        self._record("place", {"p_workplane": list(p_workplane), "area": area_id})

    def give(self, target: SnapResult | None = None) -> None:
        self.inner.give(target)
        self._record("give", target)

    def stop(self) -> None:
        self.inner.stop()
        self._record("stop", None)

    def poll(self) -> SkillStatus:
        status = self.inner.poll()
        self._record("poll", None, status)
        return status

    @property
    def failure(self) -> RobotFailure | None:
        return self.inner.failure

    @property
    def state(self) -> RobotState:
        return self.inner.state

    def __getattr__(self, name: str) -> Any:  # what else the adapter offers (history, world ...)
        return getattr(self.inner, name)


def default_path(folder: str | Path = "out/sessions") -> Path:
    """``out/sessions/YYYYmmdd-HHMMSS.mcap``, where ``run`` records by default."""
    return Path(folder) / f"{time.strftime('%Y%m%d-%H%M%S')}.mcap"


def detection_from(d: dict[str, Any]) -> Detection:
    return Detection(d["class_id"], d["instance_id"], tuple(d["p_workplane"]), d["score"], d["stamp"])


def gesture_from(m: dict[str, Any]) -> GesturePoint:
    return GesturePoint(
        m["person_id"],
        m["arm"],
        m["stamp"],
        tuple(m["p_workplane"]),
        tuple(m["p_camera"]),
        tuple(m["p_base"]) if m["p_base"] is not None else None,
        tuple(tuple(h) for h in m["hits_workplane"]),
    )
