"""The simulated world: where each object is (on the board, held, or handed over)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from modalities.cell import ObjectClass, PlaceArea
from modalities.schema import Section


@dataclass(frozen=True)
class WorldObject:
    """An object on the board when the simulated cell starts (``objects:`` in the cell file,
    ``world.objects`` in a scenario): instance id, class, workplane (x, y)."""

    id: str
    class_id: str
    at: tuple[float, float]


def read_object(s: Section, classes: Mapping[str, ObjectClass], board_size: tuple[float, float]) -> WorldObject:
    oid = s.text("id")
    cls = s.text("class")
    if cls not in classes:
        raise s.error("class", f"a class id defined under 'classes' ({', '.join(classes)})", cls)
    x, y = s.numbers("at", 2)
    if not (0 <= x <= board_size[0] and 0 <= y <= board_size[1]):
        raise s.error("at", f"a point on the {board_size[0]} x {board_size[1]} m board", [x, y])
    s.done()
    return WorldObject(oid, cls, (x, y))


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
