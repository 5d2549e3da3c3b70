"""The simulated world: where each object is (on the board, held, or handed over)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from app.cell import WorldObject
from modalities.cell import PlaceArea
from modalities.detection import Detection


@dataclass
class SimObject:
    id: str
    class_id: str
    xy: tuple[float, float]  # workplane frame; the last place on the board
    state: str = "table"  # table | held | given


class World:
    def __init__(self, objects: Iterable[WorldObject], areas: Mapping[str, PlaceArea]) -> None:
        self.objects = {o.id: SimObject(o.id, o.class_id, o.at) for o in objects}
        self.areas = areas  # the cell's own: one source for the place areas

    def see(self, detections: Iterable[Detection]) -> None:
        """A simulated robot beside a real camera: each object seen that the world does not
        hold yet joins it where it was seen (the robot's physics takes it in on its next poll)."""
        for d in detections:
            if d.instance_id not in self.objects:
                self.objects[d.instance_id] = SimObject(d.instance_id, d.class_id, (d.p_workplane[0], d.p_workplane[1]))

    def on_table(self) -> list[SimObject]:
        return [o for o in self.objects.values() if o.state == "table"]

    @property
    def held(self) -> str | None:
        return next((o.id for o in self.objects.values() if o.state == "held"), None)

    def area_of(self, object_id: str) -> str | None:
        o = self.objects[object_id]
        if o.state != "table":
            return None
        return next((a.id for a in self.areas.values() if a.contains(o.xy)), None)

    def nearest_on_table(self, xy: tuple[float, float], within_m: float) -> SimObject | None:
        best = min(self.on_table(), key=lambda o: (o.xy[0] - xy[0]) ** 2 + (o.xy[1] - xy[1]) ** 2, default=None)
        if best is None or (best.xy[0] - xy[0]) ** 2 + (best.xy[1] - xy[1]) ** 2 > within_m**2:
            return None
        return best
