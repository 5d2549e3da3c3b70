"""Scripted streams for the snap tests: gesture points, detections, utterances on a manual clock."""

from __future__ import annotations

import numpy as np

from app.cell import CellConfig
from modalities.detection import Detection, DetectionFilter
from modalities.refinery import GesturePoint
from skills.clock import ManualClock
from skills.snap.factory import create_servers
from skills.snap.inputs import SnapInputs
from skills.snap.server import SnapServer, SnapStatus

FPS = 30.0


class Rig:
    """A clock, the cell's inputs and servers, and helpers to script what happens."""

    def __init__(self, cell: CellConfig) -> None:
        self.cell = cell
        self.clock = ManualClock()
        self.inputs = SnapInputs(DetectionFilter(cell.detection, cell.robot.base_from_workplane))
        self.servers = create_servers(cell, self.inputs, self.clock)
        self.objects: list[tuple[str, str, tuple[float, float]]] = []
        self.live = True

    def detect(self, objects: list[tuple[str, str, tuple[float, float]]], age: float | None = None) -> None:
        """Objects (instance, class, workplane xy) seen every frame, or once ``age`` seconds ago."""
        self.objects, self.live = objects, age is None
        self._detect(age or 0.0)

    def _detect(self, age: float) -> None:
        objects = self.objects
        self.inputs.set_detections(
            [Detection(cls, oid, (x, y, 0.0), 0.9, self.clock.now - age) for oid, cls, (x, y) in objects]
        )

    def point(self, arm: str, xy: tuple[float, float]) -> None:
        """One gesture point of the operator (person 0) at the current time."""
        p = (xy[0], xy[1], 0.0)
        self.inputs.set_operator(0)
        self.inputs.add_gesture(GesturePoint(0, arm, self.clock.now, p, p, None, (p,)))

    def run(self, server: SnapServer, points: list[tuple[float, float]], arm: str = "right") -> SnapStatus:
        """Feed one point per frame and poll after each; stop at the first final status."""
        status = server.poll()
        for xy in points:
            self.clock.advance(1 / FPS)
            if self.live:
                self._detect(0.0)
            self.point(arm, xy)
            status = server.poll()
            if status is not SnapStatus.ACTIVE:
                break
        return status

    def hold(self, xy: tuple[float, float], n: int, noise: float = 0.0, seed: int = 0) -> list[tuple[float, float]]:
        rng = np.random.default_rng(seed)
        return [(xy[0] + rng.normal(0, noise), xy[1] + rng.normal(0, noise)) for _ in range(n)]
