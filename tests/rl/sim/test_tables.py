"""The compiled obstacle tables (:mod:`rl.sim.kernels.tables`) against the numpy path they
replace for convex polygons: the same arrays, byte for byte (signed zeros included)."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.geometry import Obstacles, _edge_tables, _piece_tables, convex_pieces
from rl.sim.kernels.tables import convex_tables
from rl.sim.world import make_layout


def _numpy_tables(polygons: list[np.ndarray]) -> list[np.ndarray]:
    pieces, concave = convex_pieces(polygons)
    assert not any(concave)
    arrays = [np.asarray(p, dtype=float).reshape(-1, 2) for p in polygons]
    vertices = np.concatenate(arrays)
    return [*_piece_tables(pieces), *_edge_tables(arrays, vertices)]


def _kernel_tables(polygons: list[np.ndarray]) -> tuple[bool, list[np.ndarray]]:
    flat = np.concatenate([np.asarray(p, dtype=float) for p in polygons])
    offsets = np.cumsum([0, *(len(p) for p in polygons)], dtype=np.int64)
    built, *tables = convex_tables(flat, offsets)
    return built, tables


def _assert_same_bytes(got: list[np.ndarray], want: list[np.ndarray]) -> None:
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g.shape == w.shape and g.dtype == w.dtype
        assert np.ascontiguousarray(g).tobytes() == np.ascontiguousarray(w).tobytes()


@st.composite
def convex_polygon(draw: st.DrawFn) -> np.ndarray:
    """A convex polygon on a circle, in either orientation, maybe closed (first vertex
    repeated), maybe with a collinear midpoint or a repeated vertex."""
    k = draw(st.integers(3, 8))
    angles = np.sort(draw(st.lists(st.floats(0.0, 6.28), min_size=k, max_size=k, unique=True)))
    radius = draw(st.floats(0.01, 0.6))
    cx, cy = draw(st.floats(-3, 3)), draw(st.floats(-3, 3))
    poly = np.column_stack([cx + radius * np.cos(angles), cy + radius * np.sin(angles)])
    if draw(st.booleans()):
        poly = poly[::-1]
    if draw(st.booleans()):
        poly = np.insert(poly, 1, (poly[0] + poly[1]) / 2, axis=0)
    if draw(st.booleans()):
        poly = np.insert(poly, 2, poly[2], axis=0)
    if draw(st.booleans()):
        poly = np.vstack([poly, poly[:1]])
    return np.ascontiguousarray(poly)


#: Coordinates where signed zeros and exact ties happen: the origin, -0.0, whole numbers.
GRID = st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, 2.0, -2.0])


@st.composite
def grid_rectangle(draw: st.DrawFn) -> np.ndarray:
    """An axis-aligned rectangle with corners on :data:`GRID` (maybe closed), each zero
    coordinate of each corner given its own sign: ties of -0.0 and +0.0."""
    x0, x1 = sorted({draw(GRID), draw(GRID)} | {3.0})[:2]
    y0, y1 = sorted({draw(GRID), draw(GRID)} | {3.0})[:2]
    poly = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    signs = np.array(draw(st.lists(st.sampled_from([1.0, -1.0]), min_size=8, max_size=8)))
    poly = np.where(poly == 0.0, signs.reshape(4, 2) * 0.0, poly)
    return np.vstack([poly, poly[:1]]) if draw(st.booleans()) else poly


@settings(max_examples=300, deadline=None)
@given(st.lists(convex_polygon() | grid_rectangle(), min_size=1, max_size=6))
def test_convex_tables_are_the_numpy_tables(polygons: list[np.ndarray]) -> None:
    pieces, concave = convex_pieces(polygons)
    assume(not any(concave))  # a circle's points can make a nearly straight turn wrong
    built, tables = _kernel_tables(polygons)
    assert built == all(len(p) >= 3 for p in pieces)  # fewer: the numpy path's case
    if built:
        _assert_same_bytes(tables, _numpy_tables(polygons))


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.lists(st.tuples(GRID, GRID), min_size=1, max_size=7).map(np.array),
        min_size=1,
        max_size=4,
    )
)
def test_the_kernel_builds_exactly_when_every_piece_is_a_convex_polygon(
    polygons: list[np.ndarray],
) -> None:
    """The rules as they read: a last vertex ``np.allclose`` to the first closes the polygon
    and is dropped; a piece of three or more vertices is convex when all its turns larger
    than 1e-12 have one sign."""
    expected = True
    for poly in polygons:
        piece = poly[:-1] if len(poly) > 1 and np.allclose(poly[0], poly[-1]) else poly
        expected = expected and len(piece) >= 3 and _turns_of_one_sign(piece)
    built, _ = _kernel_tables(polygons)
    assert built == expected


def _turns_of_one_sign(poly: np.ndarray) -> bool:
    edges = np.roll(poly, -1, axis=0) - poly
    turns = (
        edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1]
        - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    )
    turns = turns[np.abs(turns) > 1e-12]
    return bool((turns > 0).all() or (turns < 0).all())


def test_random_layouts_get_the_numpy_tables() -> None:
    rng = np.random.default_rng(5)
    for name in ("paper-s", "paper-m", "paper-l"):
        for _ in range(30):
            obstacles = list(make_layout(PAPER_SCENARIOS[name], rng, EnvOptions()).obstacles)
            built, tables = _kernel_tables(obstacles)
            assert built
            _assert_same_bytes(tables, _numpy_tables(obstacles))
            ob = Obstacles(obstacles)
            _assert_same_bytes([*ob.geom[:6], ob.edge_start, ob.edge_vec, ob.edge_box], tables)


def test_a_concave_polygon_is_left_to_the_numpy_path() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    notch = np.array([[2.0, 0.0], [3.0, 0.0], [3.0, 1.0], [2.5, 0.3], [2.0, 1.0]])
    built, _ = _kernel_tables([square, notch])
    assert not built
    ob = Obstacles([square, notch])
    assert ob.n_pieces == 4  # the square, and the notch cut into three triangles
    assert len(ob.geom[7]) == 2  # the notch's inside test
    assert ob.contains(np.array([[2.5, 0.8], [0.5, 0.5], [2.5, 0.1]])).tolist() == [
        False,
        True,
        True,
    ]
