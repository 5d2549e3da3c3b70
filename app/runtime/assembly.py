"""The one composition root: a cell assembled from its :class:`~app.cell.CellConfig` and the
ports a caller chooses.

Every way the cell runs is put together here, each caller bringing its own ports: the
simulated session and the operator calibration (the simulated cell's camera, detector, robot
and operator), ``run`` (the simulated cell, or a camera with a pose estimator and a detector,
a recogniser, a voice, a recorder), the ROS nodes (topics in, action servers for the snap
servers and the robot) and the evaluation (a simulated pointer). Two stages:

- :func:`assemble_front`: what gathers the cell's inputs. The snap inputs, the utterance queue
  the tree takes commands from, :class:`~skills.hearing.Hearing` (where a transcript goes),
  optionally an :class:`~app.runtime.gate.InputGate` in front of them (inputs made on other
  threads wait for the next tick), and the one perception pipeline on a calibrated workplane
  with the stages given (pose estimator, detector, localiser).
- :func:`assemble`: the decision layer on a front. The speaker on the caller's voice, the
  snap servers (in process on the front's inputs, or the caller's: ROS action clients), what
  the cell learns of the operator's pointing, the robot port (recorded when a recorder is
  given), the tree (the one builder, :func:`~app.runtime.decision.build_decision_layer`) and
  its observer.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import py_trees

from app.cell import CellConfig
from app.runtime.decision import build_decision_layer
from app.runtime.gate import InputGate
from app.runtime.observation import SessionObserver
from app.runtime.recording import SessionRecorder
from modalities.detection import DetectionFilter
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.workplane import Workplane
from skills.clock import Clock
from skills.events import EventLog
from skills.hearing import Hearing
from skills.perception import PerceptionPipeline
from skills.robot import RobotPort
from skills.snap.factory import create_servers, operator_learning
from skills.snap.inputs import InputWriter, SnapInputs
from skills.snap.learning import OperatorLearning
from skills.snap.server import SnapServer
from skills.speaker import Speaker, Voice
from trees.ports import CellPorts, SnapServerPort


@dataclass
class CellFront:
    """What gathers a cell's inputs (see :func:`assemble_front`).

    Attributes:
        inputs: what the snap servers read (gesture points, the operator, detections,
            what was heard: ``inputs.utterances``, consumed by the tree).
        hearing: where a transcript goes (parsed, logged, queued).
        gate: in front of the inputs and hearing when they are written from other threads
            (None: written between ticks, as the simulated cell does).
        perception: the one perception pipeline, writing to :attr:`writer` (None: no camera).
    """

    cell: CellConfig
    clock: Clock
    events: EventLog
    inputs: SnapInputs
    hearing: Hearing
    gate: InputGate | None
    perception: PerceptionPipeline | None

    @property
    def writer(self) -> InputWriter:
        """Where perception, topics and callbacks write: the gate when there is one."""
        return self.gate if self.gate is not None else self.inputs

    def hear(self, text: str, confidence: float | None = None) -> None:
        """A transcript heard now, through the gate when there is one."""
        if self.gate is not None:
            self.gate.hear(text, confidence)
        else:
            self.hearing.hear(text, confidence)


def assemble_front(cell: CellConfig, clock: Clock, events: EventLog, *, gated: bool = False,
                   workplane: Workplane | None = None, intrinsics: CameraIntrinsics | None = None,
                   **stages: Any) -> CellFront:  # fmt: skip
    """The inputs of ``cell`` on ``clock``: behind an :class:`InputGate` when ``gated`` (a
    live cell's threads write them); with the perception pipeline when a calibrated
    ``workplane`` is given, for a camera with ``intrinsics`` (default: the cell's camera) and
    the ``stages`` (``pose``, ``detector``, ``localiser``, ``detect_every``) as given."""
    inputs = SnapInputs(DetectionFilter(cell.detection, cell.robot.base_from_workplane))
    hearing = Hearing(cell, clock, events, inputs)
    gate = InputGate(inputs, hearing, clock) if gated else None
    writer: InputWriter = gate if gate is not None else inputs
    perception = None
    if workplane is not None:
        perception = PerceptionPipeline.for_cell(cell, workplane, writer, intrinsics=intrinsics, **stages)
    return CellFront(cell, clock, events, inputs, hearing, gate, perception)


def in_process_servers(front: CellFront, learning: OperatorLearning | None = None) -> dict[str, SnapServer]:
    """The cell's snap servers (``snap.servers``) in this process, on the front's inputs and
    clock, the gesture ones reading ``learning``."""
    return create_servers(front.cell, front.inputs, front.clock, learning)


@dataclass
class AssembledCell:
    """A cell with its decision layer (see :func:`assemble`); ``robot`` is the port the tree
    calls (the recorder's tap on it when recorded), ``hardware`` the caller's own."""

    front: CellFront
    speaker: Speaker
    learning: OperatorLearning | None
    servers: Mapping[str, SnapServerPort]
    robot: RobotPort
    hardware: RobotPort
    ports: CellPorts
    tree: py_trees.trees.BehaviourTree
    observer: SessionObserver
    recorder: SessionRecorder | None

    @property
    def cell(self) -> CellConfig:
        return self.front.cell


def assemble(front: CellFront, *, robot: RobotPort, voice: Voice,
             servers: Mapping[str, SnapServerPort] | None = None,
             recorder: SessionRecorder | None = None) -> AssembledCell:  # fmt: skip
    """The decision layer on ``front``: speaking with ``voice``, moving ``robot``, selecting
    through ``servers`` (default: the cell's snap servers in process, on the front's inputs,
    learning the operator's pointing when the cell says so), recorded by ``recorder`` when
    given (its clock becomes the front's).

    Raises:
        TreeSetupError: a port a behaviour needs is missing.
    """
    cell, clock, events = front.cell, front.clock, front.events
    speaker = Speaker(voice, events)
    learning = operator_learning(cell) if servers is None else None
    if servers is None:
        servers = in_process_servers(front, learning)
    tree_robot = robot
    if recorder is not None:
        recorder.clock = clock
        tree_robot = recorder.robot(robot)
    ports = CellPorts(cell, clock, events, front.inputs, servers, tree_robot, speaker, learning)
    tree = build_decision_layer(cell, ports)
    arm = getattr(robot, "arm_pose", None)  # a port that tells where its arm is (ShowsArm): drawn
    observer = SessionObserver(cell, clock, front.inputs, front.perception, arm).attach(tree, events)
    if recorder is not None:
        recorder.attach(observer, front.inputs, front.hearing)
    return AssembledCell(front, speaker, learning, servers, tree_robot, robot, ports, tree, observer, recorder)
