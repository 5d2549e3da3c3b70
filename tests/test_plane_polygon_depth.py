import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from modalities.geometry.depth import DepthImage, robust_depth, robust_depth_at, robust_depths_at
from modalities.geometry.plane import (
    Plane,
    RayHit,
    RayMiss,
    RayOutcome,
    intersect_ray,
    intersect_ray_xyz,
    intersect_rays,
)
from modalities.geometry.polygon import point_in_polygon, points_in_polygon

coord = st.floats(-3, 3, allow_nan=False)
vec = st.tuples(coord, coord, coord)


def test_plane_through_three_points_contains_them():
    pts = np.array([[0, 0, 1.0], [1, 0, 1.2], [0, 1, 0.9]])
    fit = Plane.from_points(pts)
    assert np.allclose(fit.plane.signed_distance(pts), 0)
    assert fit.rms_residual_m == pytest.approx(0, abs=1e-12)
    assert np.dot(fit.plane.normal, np.cross(pts[1] - pts[0], pts[2] - pts[0])) > 0


def test_least_squares_plane_reports_the_planarity_residual():
    pts = np.array([[0, 0, 0.0], [0, 1, 0.0], [1, 1, 0.0], [1, 0, 0.01]])
    fit = Plane.from_points(pts)
    assert fit.max_residual_m == pytest.approx(0.0025, rel=1e-3)  # the 1 cm is shared 4 ways
    assert fit.rms_residual_m == pytest.approx(0.0025, rel=1e-3)
    assert abs(fit.plane.normal[2]) > 0.999


@pytest.mark.parametrize(
    "pts",
    [
        [[0, 0, 0], [1, 1, 1], [2, 2, 2]],
        [[0, 0, 0], [1, 0, 0]],
        [[0, 0, 0], [1, 0, 0], [np.nan, 0, 1]],
    ],
)
def test_degenerate_point_sets_are_refused(pts):
    with pytest.raises(ValueError):
        Plane.from_points(pts)


@given(vec, vec, vec)
def test_a_hit_lies_on_the_plane_and_on_the_ray(n, origin, through):
    if np.linalg.norm(n) < 1e-3:
        return
    plane = Plane(np.array(n), 0.3)
    result = intersect_ray(plane, origin, through)
    if isinstance(result, RayHit):
        assert abs(plane.signed_distance(result.point)) < 1e-6 * (1 + np.abs(result.point).max())
        expected = np.asarray(origin) + result.t * (np.asarray(through) - np.asarray(origin))
        assert np.allclose(result.point, expected)
        assert result.t > 0
    else:
        assert isinstance(result, RayMiss)


@given(vec, vec, vec)
def test_scalar_ray_matches_vectorised(n, origin, through):
    if np.linalg.norm(n) < 1e-3:
        return
    plane = Plane(np.array(n), -0.2)
    points, outcome, _ = intersect_rays(plane, origin, through)
    o, x, y, z = intersect_ray_xyz(tuple(plane.normal), plane.offset, origin, through)
    assert o == outcome[0]
    if o == RayOutcome.HIT:
        assert np.allclose([x, y, z], points[0], rtol=1e-9, atol=1e-9)


def test_ray_guards():
    table = Plane(np.array([0, 0, 1.0]), 0.0)
    shoulder = [0, 0, 1.0]
    assert intersect_ray(table, shoulder, [0.1, 0, 0.9]).point == pytest.approx([1.0, 0, 0])  # type: ignore[union-attr]
    assert intersect_ray(table, shoulder, [0.1, 0, 1.0]) == RayMiss(RayOutcome.PARALLEL)
    assert intersect_ray(table, shoulder, [0.1, 0, 1.1]) == RayMiss(RayOutcome.POINTING_AWAY)
    assert intersect_ray(table, shoulder, shoulder) == RayMiss(RayOutcome.DEGENERATE)
    assert intersect_ray(table, shoulder, [np.nan, 0, 0.5]) == RayMiss(RayOutcome.NOT_FINITE)


L_SHAPE = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]


def test_polygon_is_not_its_bounding_box():
    inside = points_in_polygon([(0.5, 0.5), (1.5, 0.5), (0.5, 1.5), (1.5, 1.5), (3, 0.5), (np.nan, 1)], L_SHAPE)
    assert inside.tolist() == [True, True, True, False, False, False]


@given(st.floats(-1, 3), st.floats(-1, 3))
def test_scalar_polygon_matches_vectorised(x, y):
    assert point_in_polygon(x, y, L_SHAPE) == bool(points_in_polygon([(x, y)], L_SHAPE)[0])


def test_robust_depth_ignores_holes_and_outliers():
    data = np.full((20, 20), 1500, np.uint16)
    data[10, 10] = 0  # a hole at the pixel itself
    data[9, 9] = 9000  # beyond the valid range
    data[11, 11] = 1200
    depth = DepthImage(data, 0.001)
    assert robust_depth(depth, [(10, 10)], 5, 0.2, 6.0)[0] == pytest.approx(1.5)
    empty = DepthImage(np.zeros((20, 20), np.uint16))
    assert math.isnan(robust_depth(empty, [(10, 10)])[0])
    assert math.isnan(robust_depth(depth, [(np.nan, 3)])[0])


def test_robust_depth_at_the_border_uses_the_part_inside():
    data = np.zeros((10, 10), np.uint16)
    data[0, 0] = 800
    assert robust_depth(DepthImage(data), [(0.2, -0.4)], 5)[0] == pytest.approx(0.8)
    assert math.isnan(robust_depth(DepthImage(data), [(-30, -30)], 5)[0])


@st.composite
def depth_and_pixels(draw):
    floating = draw(st.booleans())
    h, w = 12, 16
    values = draw(st.lists(st.integers(0, 3000), min_size=h * w, max_size=h * w))
    data = np.array(values, dtype=np.float32 if floating else np.uint16).reshape(h, w)
    if floating:
        data[data % 7 == 0] = np.nan
    px = draw(st.lists(st.tuples(st.floats(-3, w + 3), st.floats(-3, h + 3)), min_size=1, max_size=5))
    window = draw(st.sampled_from([1, 3, 5]))
    return DepthImage(data, 0.001), px, window


@given(depth_and_pixels())
def test_plain_python_depth_matches_vectorised(case):
    depth, px, window = case
    expected = robust_depth(depth, px, window, 0.2, 2.5)
    one_by_one = [robust_depth_at(depth, u, v, window, 0.2, 2.5) for u, v in px]
    gathered = robust_depths_at(depth, px, window, 0.2, 2.5)
    assert np.allclose(one_by_one, expected, equal_nan=True)
    assert np.allclose(gathered, expected, equal_nan=True)
