"""The compiled kernels against independent oracles (shapely, planner.model.geometry, scipy, numpy).

Segment tests and rays are checked against shapely, geodesic distances against the
planner's own visibility-graph Dijkstra (:class:`planner.model.geometry.FlightGeometry`), the
all-pairs Dijkstra against scipy, the nearest-k selection against a stable numpy argsort.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from scipy.sparse.csgraph import csgraph_from_dense, shortest_path
from shapely import LineString, Polygon

from planner.model.geometry import FlightGeometry
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.drone_sim import DIRECTIONS, DONE, LOST, DroneSim
from rl.sim.geometry import Geodesics, Obstacles
from rl.sim.kernels import graph as kernels_graph
from rl.sim.kernels.events import seg_point
from rl.sim.kernels.observations import _nearest
from rl.sim.world import make_layout

#: A rectangle (binary-exact corners), a triangle, a concave L and a notched concave shape.
POLYGONS = [
    ((0.25, 0.25), (0.75, 0.25), (0.75, 0.625), (0.25, 0.625)),
    ((-0.9, -0.2), (-0.3, -0.1), (-0.6, 0.5)),
    ((0.3, -0.9), (1.2, -0.9), (1.2, -0.7), (0.5, -0.7), (0.5, -0.1), (0.3, -0.1)),
    ((-1.0, 0.8), (0.0, 0.8), (0.0, 1.4), (-0.5, 1.0), (-1.0, 1.4)),
]
OBSTACLES = Obstacles(POLYGONS)
SHAPES = [Polygon(p) for p in POLYGONS]
SHRUNK = [p.buffer(-1e-7, join_style="mitre") for p in SHAPES]
#: Coordinates on a 1 um grid: exact touches happen, degenerate micro-segments (which
#: shapely mishandles) do not.
coord = st.integers(-1_300_000, 1_500_000).map(lambda i: i / 1e6)


def _shapely_enters(a: tuple[float, float], b: tuple[float, float]) -> bool | None:
    """Interiors meet (shapely's DE-9IM); None when it is within 1e-7 km of the boundary."""
    if a == b:
        inside = [p.contains(shapely.Point(a)) for p in SHAPES]
        near = [p.boundary.distance(shapely.Point(a)) < 1e-7 for p in SHAPES]
        return None if any(near) else any(inside)
    seg = LineString([a, b])
    meets = any(p.relate_pattern(seg, "T********") for p in SHAPES)
    clearly = any(p.intersects(seg) for p in SHRUNK)
    return None if meets != clearly else meets


@settings(max_examples=400, deadline=None)
@given(coord, coord, coord, coord)
def test_segments_enter_matches_shapely(ax: float, ay: float, bx: float, by: float) -> None:
    want = _shapely_enters((ax, ay), (bx, by))
    assume(want is not None)
    got = OBSTACLES.segments_enter(np.array([ax, ay]), np.array([bx, by]))
    assert bool(got) == want


@pytest.mark.parametrize(
    ("a", "b", "enters"),
    [
        ((0.0, 0.25), (1.0, 0.25), False),  # along the rectangle's bottom edge
        ((0.5, 0.875), (1.0, 0.375), False),  # touches the corner (0.75, 0.625) only
        ((0.0, 0.0), (0.25, 0.25), False),  # ends on a vertex
        ((0.125, 0.125), (0.375, 0.375), True),  # crosses a corner into the interior
        ((0.0, 0.0), (1.0, 0.8), True),  # straight through the rectangle
        ((0.6, -0.2), (1.0, -0.2), False),  # through the L's notch, outside it
        ((0.3, -0.9), (0.5, -0.7), True),  # outer to reflex corner: inside the L only
        ((0.5, 0.5), (0.5, 0.5), True),  # a point inside
        ((-0.5, 1.2), (-0.5, 1.2), False),  # a point in the notch of the last shape
    ],
)
def test_segments_enter_boundary_cases(
    a: tuple[float, float], b: tuple[float, float], enters: bool
) -> None:
    assert bool(OBSTACLES.segments_enter(np.array(a), np.array(b))) is enters
    if a != b:
        seg = LineString([a, b])
        assert any(p.relate_pattern(seg, "T********") for p in SHAPES) is enters


def test_rays_match_shapely() -> None:
    rng = np.random.default_rng(0)
    origins = rng.uniform(-1.3, 1.5, (200, 2))
    dirs = DIRECTIONS[1:]
    got = OBSTACLES.rays(origins, dirs, 0.5)
    bounds = shapely.union_all([p.boundary for p in SHAPES])
    want = np.full_like(got, 0.5)
    for i, o in enumerate(origins):
        for j, d in enumerate(dirs):
            hit = LineString([o, o + 0.5 * d]).intersection(bounds)
            if not hit.is_empty:
                want[i, j] = shapely.Point(o).distance(hit)
    assert_allclose(got, want, atol=1e-9)


def _outside(points: np.ndarray) -> np.ndarray:
    return np.array([not any(p.intersects(shapely.Point(q)) for p in SHAPES) for q in points])


def test_geodesics_match_planner_visibility_graph() -> None:
    rng = np.random.default_rng(1)
    targets = rng.uniform(-1.3, 1.5, (40, 2))
    targets = targets[_outside(targets)][:12]
    points = rng.uniform(-1.3, 1.5, (80, 2))
    points = points[_outside(points)][:30]
    geo = Geodesics(OBSTACLES, targets)
    dist, way, _ = geo.query(points)
    oracle = FlightGeometry(POLYGONS)
    want = np.array([[oracle.distance(tuple(p), tuple(t)) for t in targets] for p in points])
    assert_allclose(dist, want, rtol=1e-9, atol=1e-12)
    # The waypoint direction is a direction of steepest descent of the true distance.
    h = 1e-5
    for i, p in enumerate(points[:10]):
        for k, t in enumerate(targets):
            if dist[i, k] > 10 * h:
                step = oracle.distance(tuple(p + h * way[i, k]), tuple(t))
                assert step == pytest.approx(want[i, k] - h, abs=1e-8)


def test_geodesics_between_targets_match_planner() -> None:
    rng = np.random.default_rng(2)
    targets = rng.uniform(-1.3, 1.5, (40, 2))
    targets = targets[_outside(targets)][:15]
    geo = Geodesics(OBSTACLES, targets)
    oracle = FlightGeometry(POLYGONS)
    want = np.array([[oracle.distance(tuple(a), tuple(b)) for b in targets] for a in targets])
    assert_allclose(geo.tt, want, rtol=1e-9, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.integers(2, 30), st.integers(0, 2**32 - 1), st.floats(0.0, 0.9))
def test_shortest_paths_equal_scipy(n: int, seed: int, sparsity: float) -> None:
    rng = np.random.default_rng(seed)
    graph = rng.uniform(0.0, 2.0, (n, n))
    graph[rng.random((n, n)) < sparsity] = np.inf
    np.fill_diagonal(graph, 0.0)
    want = shortest_path(csgraph_from_dense(graph, null_value=np.inf), method="D")
    assert_array_equal(kernels_graph.shortest_paths(graph), want)


@settings(max_examples=50, deadline=None)
@given(st.integers(2, 30), st.integers(0, 2**32 - 1), st.floats(0.0, 0.9))
def test_shortest_paths_from_stop_early_with_the_same_bits(
    n: int, seed: int, sparsity: float
) -> None:
    """Rows of chosen sources, ended once a chosen node is settled: that node's entry (and
    every full row) is the all-pairs search's, bit for bit; the others are upper bounds."""
    rng = np.random.default_rng(seed)
    graph = rng.uniform(0.0, 2.0, (n, n))
    graph[rng.random((n, n)) < sparsity] = np.inf
    np.fill_diagonal(graph, 0.0)
    full = kernels_graph.shortest_paths(graph)
    sources = rng.integers(0, n, 2 * n).astype(np.int64)
    stop = np.where(rng.random(2 * n) < 0.5, rng.integers(0, n, 2 * n), -1).astype(np.int64)
    rows = kernels_graph.shortest_paths_from(graph, sources, stop)
    for q, (s, e) in enumerate(zip(sources, stop, strict=True)):
        if e < 0:
            assert_array_equal(rows[q], full[s])
        else:
            assert rows[q, e] == full[s, e] or (np.isinf(full[s, e]) and np.isinf(rows[q, e]))
            assert np.all(rows[q] >= full[s])


def test_geodesics_to_and_from_the_last_target_are_the_all_pairs_rows() -> None:
    """What the simulation reads (truck row and column) equals the full matrix's bits."""
    for n in (4, 15):
        rng = np.random.default_rng(n)
        cfg = PAPER_SCENARIOS["paper-l"] if n == 15 else PAPER_SCENARIOS["paper-s"]
        for _ in range(5):
            lay = make_layout(cfg, rng, EnvOptions())
            obstacles = Obstacles(lay.obstacles)  # type: ignore[arg-type]
            geo = Geodesics(obstacles, np.vstack([lay.customers, lay.truck[None]]))
            full = kernels_graph.shortest_paths(geo._graph)[
                len(geo.vertices) :, len(geo.vertices) :
            ]
            assert_array_equal(geo.from_last, full[-1])
            assert_array_equal(geo.to_last, full[:, -1])
            assert_array_equal(geo.tt, full)


def test_drones_at_one_point_share_their_geodesic_rows() -> None:
    """At the start every drone is at the truck: the copied rows equal a fresh query's."""
    opt = EnvOptions(actions="8dir")
    sim = DroneSim(make_layout(PAPER_SCENARIOS["paper-m"], np.random.default_rng(3), opt), opt)
    g, w, _ = sim.geo.query(sim.pos)
    assert_array_equal(sim.G, g)
    assert_array_equal(sim.W, w)
    assert np.all(sim.move_ok == sim.move_ok[0])


@settings(max_examples=300, deadline=None)
@given(coord, coord, coord, coord, coord, coord)
def test_seg_point_matches_shapely(
    ax: float, ay: float, bx: float, by: float, px: float, py: float
) -> None:
    d, t = seg_point(ax, ay, bx, by, px, py)
    seg = LineString([(ax, ay), (bx, by)]) if (ax, ay) != (bx, by) else shapely.Point(ax, ay)
    assert d == pytest.approx(seg.distance(shapely.Point(px, py)), abs=1e-12)
    assert 0.0 <= t <= 1.0


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.sampled_from([0.0, 0.5, 1.0, 2.0, np.inf]) | st.floats(0, 3), max_size=30),
    st.integers(0, 6),
)
def test_nearest_is_a_stable_argsort(values: list[float], k: int) -> None:
    d = np.array(values, dtype=float)
    out = np.full(k, -1, dtype=np.int64)
    m = _nearest(d, out)
    assert m == min(k, len(d))
    assert_array_equal(out[:m], np.argsort(d, kind="stable")[:m])


def _random_actions(opt: EnvOptions, rng: np.random.Generator, n: int) -> np.ndarray:
    if opt.continuous:
        return rng.uniform(-1.0, 1.0, (n, 2))
    return rng.integers(0, opt.n_actions, n)


@pytest.mark.parametrize("actions", ["8dir", "continuous"])
@pytest.mark.parametrize("scenario", ["paper-s", "paper-l"])
def test_cached_geodesics_equal_a_fresh_query(scenario: str, actions: str) -> None:
    """Rows kept for drones that did not move equal a recomputation from scratch (bit for
    bit for discrete actions; continuous ones measure lengths with sqrt, within 1e-15)."""
    opt = EnvOptions(actions=actions)  # type: ignore[arg-type]
    rng = np.random.default_rng(5)
    sim = DroneSim(make_layout(PAPER_SCENARIOS[scenario], rng, opt), opt)
    dirs = DIRECTIONS[1:9]
    for t in range(60):
        sim.step(_random_actions(opt, rng, sim.n))
        if t == 30:  # moved by hand: the next refresh must notice
            sim.pos[0] += 0.05
            sim.refresh()
        cand = sim.pos[:, None, :] + dirs[None, :, :] * sim.step_km
        g, w, blocked = sim.geo.query(sim.pos, cand)
        if opt.continuous:
            assert_allclose(sim.G, g, rtol=1e-15, atol=1e-15)
            assert_allclose(sim.W, w, rtol=0, atol=1e-14)
            assert sim.move_ok.shape == (sim.n, 0)
        else:
            assert_array_equal(sim.G, g)
            assert_array_equal(sim.W, w)
            assert_array_equal(sim.move_ok[:, 1:], ~blocked)


@pytest.mark.parametrize("actions", ["8dir", "continuous"])
def test_finished_drones_get_exactly_zero(actions: str) -> None:
    """The VecEnv relies on it for its no-op slots."""
    opt = EnvOptions(actions=actions)  # type: ignore[arg-type]
    rng = np.random.default_rng(7)
    sim = DroneSim(make_layout(PAPER_SCENARIOS["paper-m"], rng, opt), opt)
    seen = 0
    for _ in range(200):
        idle = (sim.status == DONE) | (sim.status == LOST)
        r, terminated, truncated = sim.step(_random_actions(opt, rng, sim.n))
        assert np.all(r[idle] == 0.0)
        seen += int(idle.sum())
        if terminated or truncated:
            break
    assert seen > 0


def test_inlined_hypot_equals_math_hypot_bit_for_bit() -> None:
    """The geodesic kernels' inlined hypot must give libm's bits (the discrete action sets'
    recorded episodes depend on them), on ordinary and on edge-case arguments."""
    from numba import njit

    from rl.sim.kernels.geometry import hypot

    @njit(cache=False)
    def mismatches(x: np.ndarray, y: np.ndarray) -> int:
        bad = 0
        for i in range(x.shape[0]):
            a, b = hypot(x[i], y[i]), math.hypot(x[i], y[i])
            if not (a == b or (math.isnan(a) and math.isnan(b))):
                bad += 1
        return bad

    rng = np.random.default_rng(0)
    scale = 10.0 ** rng.uniform(-8, 2, (2, 400_000))
    x, y = rng.normal(0.0, 1.0, (2, 400_000)) * scale
    edge = np.array([0.0, -0.0, 1e-300, 1e300, np.inf, -np.inf, np.nan, 3.0, 1e-20, 2.0**-54])
    ex, ey = (a.ravel() for a in np.meshgrid(edge, edge))
    assert mismatches(x, y) == 0
    assert mismatches(np.concatenate([ex, x[:1000]]), np.concatenate([ey, x[:1000]])) == 0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(coord, coord), min_size=1, max_size=12))
def test_visibility_graph_is_the_segment_test_and_hypot(points: list[tuple[float, float]]) -> None:
    """Each entry: ``inf`` where the segment between two nodes enters an obstacle
    (:meth:`Obstacles.segments_enter`), else ``np.hypot`` of the difference; 0 on the
    diagonal. Nodes include obstacle vertices (touching) and repeated points."""
    nodes = np.concatenate([np.array(points), OBSTACLES.vertices[::3], np.array(points[:1])])
    dist = np.hypot(*(nodes[:, None, :] - nodes[None, :, :]).transpose(2, 0, 1))
    blocked = OBSTACLES.segments_enter(nodes[:, None, :], nodes[None, :, :])
    want = np.where(blocked, np.inf, dist)
    np.fill_diagonal(want, 0.0)
    assert_array_equal(kernels_graph.visibility_graph(nodes, OBSTACLES.geom), want)


def test_a_closed_concave_polygon_keeps_its_inside_test() -> None:
    """An L given closed (first vertex repeated) whose only reflex corner is the first: the
    triangulation's internal diagonals lie inside the polygon, so a segment along one
    enters it (the closing vertex once hid that corner's turn, and so the polygon's
    inside test)."""
    ell = [(1.0, 1.0), (1.0, 2.0), (0.0, 2.0), (0.0, 0.0), (2.0, 0.0), (2.0, 1.0)]
    obstacles = Obstacles([[*ell, ell[0]]])
    shape = Polygon(ell)
    boundary = shape.boundary
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(shape))
    diagonals = set()
    for tri in tris:
        corners = list(tri.exterior.coords)[:3]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            if not boundary.covers(LineString([a, b])):
                diagonals.add((a, b))
    assert diagonals
    for a, b in diagonals:
        assert obstacles.segments_enter(np.array(a), np.array(b)), (a, b)
