"""The demo's script: what the simulated operator says and points at in ``make demo``, on any
cell's own objects and areas."""

from __future__ import annotations

from app.cell import CellConfig
from app.errors import InputError
from app.sim.cell import Point, Say


def script_for(cell: CellConfig) -> tuple[list[Say | Point], float]:
    """The demo's session on ``cell``'s own objects and areas (the paper's tasks on the default
    cell): T1, two objects of two classes with several instances sorted into the first two
    areas by pointing; T2, the first class named and its second instance pointed at 4 cm short
    (the pointing error's overshoot lands nearer its neighbour: the name decides), put into the
    first area; T3, a class with one instance asked for by speech alone.

    Raises:
        InputError: the cell has too few graspable objects or no area for it.
    """
    graspable = [o for o in cell.objects if cell.classes[o.class_id].graspable]
    by_class: dict[str, list[str]] = {}
    for o in graspable:
        by_class.setdefault(o.class_id, []).append(o.id)
    several = [c for c, ids in by_class.items() if len(ids) >= 2]
    areas = list(cell.areas.values())
    if len(several) < 2 or not areas:
        raise InputError(f"--cell {cell.source}: the demo needs two classes with two or more graspable objects "
                         f"each on the board (objects:) and a place area (areas:)")  # fmt: skip
    first_area, second_area = areas[0], areas[1 % len(areas)]
    first, second = by_class[several[0]], by_class[several[1]]
    s: list[Say | Point] = []
    t = 0.0
    for obj, area in ((first[0], first_area.id), (second[-1], second_area.id)):  # T1
        s += [Say(t, "pick"), Point(t + 0.5, obj, 2.0), Say(t + 7.0, "place"), Point(t + 7.5, area, 2.0)]
        t += 13.0
    named = cell.classes[several[0]].names[0]
    x, y = next(o.at for o in cell.objects if o.id == first[1])
    s += [Say(t, f"pick up the {named}"), Point(t + 0.5, (x, max(y - 0.04, 0.0)), 2.0, meant=first[1]),
          Say(t + 7.0, f"put it in the {first_area.names[0]}", meant=first_area.id)]  # fmt: skip
    t += 12.0
    single = [c for c, ids in by_class.items() if len(ids) == 1]
    if single:
        s += [Say(t, f"give me the {cell.classes[single[0]].names[0]} please", meant=by_class[single[0]][0])]  # T3
        t += 9.0
    return s, t
