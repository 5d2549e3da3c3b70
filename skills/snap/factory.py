"""The snap servers of a cell, built from its configuration."""

from __future__ import annotations

from typing import Protocol

from modalities.cell import Board, Catalogue, OperatorBody, RobotMount
from modalities.pointing_calibration import OperatorCalibration
from skills.clock import Clock
from skills.snap.gesture import GestureToArea, GestureToObject
from skills.snap.inputs import SnapInputs
from skills.snap.params import SnapParams
from skills.snap.server import SnapServer
from skills.snap.speech import SpeechToArea, SpeechToObject
from skills.snap.strategy import SnapContext, SnapStrategy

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


def create_servers(cell: SnapCell, inputs: SnapInputs, clock: Clock) -> dict[str, SnapServer]:
    """One server per strategy named in the cell's ``snap.servers``, all on ``inputs``."""
    context = SnapContext(inputs, cell.snap, cell.classes, cell.groups, cell.areas, cell.robot.base_from_workplane,
                          cell.board.size[0] * cell.board.size[1], cell.calibration,
                          cell.operator.handedness)  # fmt: skip
    names = dict.fromkeys(n for names in cell.snap.servers.values() for n in names)
    return {n: SnapServer(n, STRATEGIES[n](context), clock, cell.snap.timeout_s) for n in names}
