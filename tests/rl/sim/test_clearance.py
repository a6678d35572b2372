"""``EnvOptions.clearance_km``: shortest paths that keep a clearance from the walls."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from planner.model.errors import InputError
from planner.model.geometry import FlightGeometry
from rl.sim.config import EnvOptions
from rl.sim.geometry import Geodesics, Obstacles, pushed_out

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
L_SHAPE = [(0.0, 0.0), (2.0, 0.0), (2.0, 0.5), (0.5, 0.5), (0.5, 2.0), (0.0, 2.0)]


def test_clearance_is_validated() -> None:
    with pytest.raises(InputError, match="clearance_km"):
        EnvOptions(clearance_km=-0.001)
    with pytest.raises(InputError, match="clearance_km"):
        EnvOptions(clearance_km=1.0)


@pytest.mark.parametrize("poly", [SQUARE, SQUARE[::-1]])
def test_square_corners_move_out_diagonally_either_orientation(poly: np.ndarray) -> None:
    got = pushed_out([poly], 0.01)
    want = poly + 0.01 * np.sign(poly - 0.5)
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_every_pushed_corner_keeps_the_clearance_from_the_polygon() -> None:
    shape = shapely.Polygon(L_SHAPE)
    for q in pushed_out([np.array(L_SHAPE)], 0.002):
        # convex corners: exactly the clearance; the reflex one moves into the open too
        assert shape.distance(shapely.Point(q)) >= 0.002 * (1 - 1e-9)


def test_paths_with_clearance_are_a_little_longer_and_never_touch() -> None:
    obstacles = Obstacles([SQUARE.tolist()])
    targets = np.array([[2.0, 0.5], [-1.0, 0.5]])
    exact = Geodesics(obstacles, targets)
    clear = Geodesics(obstacles, targets, clearance_km=0.001)
    oracle = FlightGeometry([tuple(map(tuple, SQUARE))])
    want = oracle.distance((-1.0, 0.5), (2.0, 0.5))
    assert exact.from_last[0] == pytest.approx(want, abs=1e-12)
    assert want < clear.from_last[0] < want + 4 * 0.001
    # the legs between pushed corners run along the walls at the clearance
    square = shapely.Polygon(SQUARE)
    for a, b in zip(clear.vertices, np.roll(clear.vertices, -1, axis=0), strict=True):
        leg = shapely.LineString([tuple(a), tuple(b)])
        assert leg.distance(square) == pytest.approx(0.001, rel=1e-9)
