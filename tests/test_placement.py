import math

from modalities.cell import PlaceArea
from skills.placement import free_spot

AREA = PlaceArea("a", ("a",), (0.5, 0.5), (0.2, 0.2))


def test_an_empty_area_gets_its_centre():
    assert free_spot(AREA, [(0.1, 0.1)]) == (0.5, 0.5)  # far away: ignored


def test_objects_already_there_are_kept_clear_of():
    spot = free_spot(AREA, [(0.5, 0.5)])
    assert AREA.contains(spot) and math.dist(spot, (0.5, 0.5)) > 0.09
    spot2 = free_spot(AREA, [(0.5, 0.5), spot])
    assert AREA.contains(spot2) and min(math.dist(spot2, p) for p in [(0.5, 0.5), spot]) > 0.06


def test_only_objects_inside_or_just_outside_the_area_move_the_spot():
    """An object 5 cm outside the edge may be in the way of one put down there; one a whole
    area's size from the centre (10 cm outside) is not, however its coordinates round."""
    assert free_spot(AREA, [(0.5, 0.3), (0.5, 0.3 + 1e-12), (0.7, 0.5 - 1e-12)]) == (0.5, 0.5)
    spot = free_spot(AREA, [(0.5, 0.37)])  # 3 cm below the lower edge
    assert AREA.contains(spot) and spot[1] > 0.5


def test_the_spot_stays_within_the_robots_reach_and_any_spot_serves_when_none_is():
    occupied = [(0.5, 0.5)]
    anywhere = free_spot(AREA, occupied)
    near_side = free_spot(AREA, occupied, reachable=lambda xy: xy[1] <= 0.45)  # the robot reaches the lowest quarter
    assert near_side[1] <= 0.45 and AREA.contains(near_side)
    assert anywhere[1] > 0.45 or anywhere == near_side
    assert free_spot(AREA, occupied, reachable=lambda xy: False) == anywhere  # it says why when sent there


def test_the_cells_robot_reaches_the_near_board_not_its_far_corners(cell):
    assert cell.robot.reaches((0.4, 0.3)) and cell.robot.reaches((0.05, 0.05))
    assert not cell.robot.reaches((0.03, 0.57)) and not cell.robot.reaches((0.77, 0.57))
