"""What the decision layer is given in ``setup()``: the cell's ports, in one object."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from modalities.cell import CellConfig
from modalities.speech import UtteranceQueue
from skills.clock import Clock
from skills.events import EventLog
from skills.robot import RobotPort
from skills.snap.inputs import SnapInputs
from skills.snap.server import SnapServerPort
from skills.speaker import Speaker


@dataclass
class CellPorts:
    """The ports of a cell (simulated or real), handed to every behaviour's ``setup``:
    ``BehaviourTree.setup(ports=..., snap_servers=ports.snap_servers)`` (see
    ``app.runtime.decision.build_decision_layer``). The place areas, objects and phrases are
    the cell's (``cell``): one source for each fact.
    """

    cell: CellConfig
    clock: Clock
    events: EventLog
    utterances: UtteranceQueue
    inputs: SnapInputs
    snap_servers: Mapping[str, SnapServerPort]
    robot: RobotPort
    speaker: Speaker
