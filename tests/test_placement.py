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
