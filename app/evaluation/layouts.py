"""Where the protocols put their targets (workplane frame, metres)."""

from __future__ import annotations

from modalities.cell import PlaceArea

BOARD = (0.80, 0.60)
CENTRE = (0.40, 0.30)

# P1: ten ArUco targets spread over the board, two rows of five.
P1_TARGETS = [(x, y) for y in (0.15, 0.42) for x in (0.10, 0.25, 0.40, 0.55, 0.70)]

# P2: four bolts in a square of side l in the middle of the board. B1, B2: the row nearer the
# camera (farther from the operator); B1 and B3 on the operator's right (low x).
P2_SIDES_CM = (40, 30, 20, 10, 8, 6, 4, 2)


def p2_bolts(side_m: float) -> dict[str, tuple[float, float]]:
    h = side_m / 2
    x, y = CENTRE
    return {"B1": (x - h, y - h), "B2": (x + h, y - h), "B3": (x - h, y + h), "B4": (x + h, y + h)}


# P3: square areas of side l. The paper moved three areas over the board; here the board is
# tiled with areas of side l, all present at once: every area has neighbours on every side,
# so an error in any direction is a wrong area (a stricter test), the fallback acting only
# beyond the outer areas.
P3_SIDES_CM = (20, 10, 5)


def p3_tiles(side_m: float) -> list[PlaceArea]:
    nx, ny = round(BOARD[0] / side_m), round(BOARD[1] / side_m)
    return [
        PlaceArea(f"a{i}_{j}", (f"area {i} {j}",), ((i + 0.5) * side_m, (j + 0.5) * side_m), (side_m, side_m))
        for j in range(ny)
        for i in range(nx)
    ]
