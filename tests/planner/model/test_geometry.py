"""Shortest obstacle-avoiding paths."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from planner.model.geometry import FlightGeometry, point_polyline_distance, polyline_length

SQUARE = ((1.0, -1.0), (3.0, -1.0), (3.0, 1.0), (1.0, 1.0))


def test_no_obstacles_is_straight_line():
    geo = FlightGeometry([])
    length, path = geo.shortest_path((0, 0), (3, 4))
    assert_allclose(length, 5.0)
    assert path == ((0.0, 0.0), (3.0, 4.0))


def test_detour_around_square_touches_vertices():
    geo = FlightGeometry([SQUARE])
    length, path = geo.shortest_path((0.0, 0.0), (4.0, 0.0))
    assert_allclose(length, 2 * math.sqrt(2) + 2)
    assert path[1] in {(1.0, 1.0), (1.0, -1.0)}
    assert path[0] == (0.0, 0.0) and path[-1] == (4.0, 0.0)
    assert_allclose(polyline_length(path), length)
    assert geo.path_incursion(path) is None


def test_path_reversed_for_reverse_query():
    geo = FlightGeometry([SQUARE])
    _, forward = geo.shortest_path((0.0, 0.0), (4.0, 0.5))
    _, backward = geo.shortest_path((4.0, 0.5), (0.0, 0.0))
    assert backward == forward[::-1]


def test_boundary_touching_segment_is_clear():
    geo = FlightGeometry([SQUARE])
    assert geo.segment_clear((0.0, 1.0), (4.0, 1.0))  # along the top edge
    assert geo.segment_clear((0.0, 2.0), (2.0, 1.0))  # touches a point of the edge
    assert not geo.segment_clear((0.0, 0.9), (4.0, 0.9))
    assert not geo.segment_clear((1.0, -1.0), (3.0, 1.0))  # diagonal through the interior


def test_concave_obstacle():
    u_shape = ((0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3))
    geo = FlightGeometry([u_shape])
    # From inside the U's notch to below it: out over a top corner and around.
    length, path = geo.shortest_path((1.5, 2.0), (1.5, -1.0))
    assert length > 3.0
    assert geo.path_incursion(path) is None
    assert_allclose(polyline_length(path), length)


def test_containment_is_strict():
    geo = FlightGeometry([SQUARE])
    assert geo.containing_obstacle((2.0, 0.0)) == 0
    assert geo.containing_obstacle((1.0, 0.0)) is None
    assert geo.containing_obstacle((5.0, 0.0)) is None


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(st.floats(-3, 0.9), st.floats(-3, 3)),
    st.tuples(st.floats(3.1, 6), st.floats(-3, 3)),
)
def test_shortest_path_is_valid_and_not_shorter_than_straight(a, b):
    geo = FlightGeometry([SQUARE, ((4.0, 1.5), (5.0, 1.5), (5.0, 2.5), (4.0, 2.5))])
    if geo.containing_obstacle(b) is not None:
        return
    length, path = geo.shortest_path(a, b)
    assert length >= math.dist(a, b) - 1e-12
    assert_allclose(polyline_length(path), length, rtol=1e-12)
    assert geo.path_incursion(path) is None


def test_point_polyline_distance():
    assert_allclose(point_polyline_distance((1.0, 1.0), [(0, 0), (2, 0)]), 1.0)
    assert_allclose(point_polyline_distance((3.0, 0.0), [(0, 0), (2, 0)]), 1.0)
