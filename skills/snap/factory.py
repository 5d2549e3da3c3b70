"""The snap servers of a cell, built from its configuration."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

from modalities.cell import Board, Catalogue, OperatorBody, PlaceArea, RobotMount
from modalities.pointing_calibration import OperatorCalibration
from skills.clock import Clock
from skills.snap.gesture import GestureToArea, GestureToObject
from skills.snap.inputs import SnapInputs
from skills.snap.learning import OperatorLearning
from skills.snap.params import SnapParams
from skills.snap.server import SnapServer
from skills.snap.speech import SpeechToArea, SpeechToObject
from skills.snap.strategy import SnapContext, SnapStrategy, prior_pointing

STRATEGIES: dict[str, type[SnapStrategy]] = {
    s.name: s for s in (GestureToObject, GestureToArea, SpeechToObject, SpeechToArea)
}


class SnapCell(Catalogue, Protocol):
    """What the snap servers read of a cell: the catalogue, the snap settings, the robot's
    mount, the board, the operator (their handedness) and their calibration (or None)."""

    @property
    def snap(self) -> SnapParams: ...
    @property
    def robot(self) -> RobotMount: ...
    @property
    def board(self) -> Board: ...
    @property
    def calibration(self) -> OperatorCalibration | None: ...
    @property
    def operator(self) -> OperatorBody: ...


def operator_learning(cell: SnapCell) -> OperatorLearning | None:
    """What the cell learns of its operator's pointing, from the cell's prior spread (None:
    ``snap.learn`` is off). Hand the same one to :func:`create_servers` and the cell's ports."""
    if not cell.snap.learn:
        return None
    return OperatorLearning(lambda arm: prior_pointing(cell.snap, cell.calibration, cell.operator.handedness, arm))


def snap_context(cell: SnapCell, inputs: SnapInputs, learning: OperatorLearning | None = None,
                 areas: Mapping[str, PlaceArea] | None = None) -> SnapContext:  # fmt: skip
    """What every strategy of ``cell`` reads, on ``inputs``: the cell's place areas, or
    ``areas`` (a protocol's own layout)."""
    return SnapContext(inputs, cell.snap, cell.classes, cell.groups, cell.areas if areas is None else areas,
                       cell.board.size[0] * cell.board.size[1], cell.calibration,
                       cell.operator.handedness, learning)  # fmt: skip


def create_servers(cell: SnapCell, inputs: SnapInputs, clock: Clock,
                   learning: OperatorLearning | None = None) -> dict[str, SnapServer]:  # fmt: skip
    """One server per strategy named in the cell's ``snap.servers``, all on ``inputs``, the
    gesture ones reading ``learning`` (:func:`operator_learning`)."""
    context = snap_context(cell, inputs, learning)
    names = dict.fromkeys(n for names in cell.snap.servers.values() for n in names)
    return {n: SnapServer(n, STRATEGIES[n](context), clock, cell.snap.timeout_s) for n in names}
