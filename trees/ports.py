"""What the decision layer is given in ``setup()``: the cell's ports, in one object."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from modalities.cell import Board, Catalogue, OperatorBody, RobotMount
from modalities.refinery import RefineryParams
from skills.clock import Clock
from skills.events import EventLog
from skills.robot import RobotPort
from skills.snap.inputs import SnapInputs
from skills.snap.learning import OperatorLearning
from skills.snap.params import SnapParams
from skills.snap.server import SnapServerPort
from skills.speaker import Speaker
from trees.settings import DialogueParams


class TreeCell(Catalogue, Protocol):
    """What the decision layer reads of a cell: its catalogue, dialogue, phrases, snap
    dispatch, the gesture points' freshness, the robot's mount, the board and where the
    operator stands (the left and right of a question are theirs)."""

    @property
    def dialogue(self) -> DialogueParams: ...
    @property
    def snap(self) -> SnapParams: ...
    @property
    def gesture(self) -> RefineryParams: ...
    @property
    def robot(self) -> RobotMount: ...
    @property
    def board(self) -> Board: ...
    @property
    def operator(self) -> OperatorBody: ...
    def phrase(self, key: str, **fields: Any) -> str: ...


@dataclass
class CellPorts:
    """The ports of a cell (simulated or real), handed to every behaviour's ``setup``:
    ``BehaviourTree.setup(ports=..., snap_servers=ports.snap_servers)`` (see
    ``app.runtime.decision.build_decision_layer``). The place areas, objects and phrases are
    the cell's (``cell``): one source for each fact. ``learning``: what the cell learns of
    the operator's pointing (the snap servers' own, :func:`skills.snap.factory.operator_learning`),
    told of each selection the operator let the robot finish; None: nothing is learned.
    What was heard is ``inputs.utterances``, the one store the speech strategies read too.
    """

    cell: TreeCell
    clock: Clock
    events: EventLog
    inputs: SnapInputs
    snap_servers: Mapping[str, SnapServerPort]
    robot: RobotPort
    speaker: Speaker
    learning: OperatorLearning | None = None
