"""The snap servers of a cell, built from its configuration."""

from __future__ import annotations

from modalities.cell import CellConfig
from skills.clock import Clock
from skills.snap.gesture import GestureToArea, GestureToObject
from skills.snap.inputs import SnapInputs
from skills.snap.server import SnapServer
from skills.snap.speech import SpeechToArea, SpeechToObject
from skills.snap.strategy import SnapContext, SnapStrategy

STRATEGIES: dict[str, type[SnapStrategy]] = {
    s.name: s for s in (GestureToObject, GestureToArea, SpeechToObject, SpeechToArea)
}


def create_servers(cell: CellConfig, inputs: SnapInputs, clock: Clock) -> dict[str, SnapServer]:
    """One server per strategy named in the cell's ``snap.servers``, all on ``inputs``."""
    context = SnapContext(inputs, cell.snap, cell.classes, cell.groups, cell.areas, cell.robot.base_from_workplane)
    names = dict.fromkeys(n for names in cell.snap.servers.values() for n in names)
    return {n: SnapServer(n, STRATEGIES[n](context), clock, cell.snap.timeout_s) for n in names}
