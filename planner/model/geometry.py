"""Drone flight geometry: shortest paths around obstacle polygons.

Shortest paths in the plane around polygonal obstacles bend only at obstacle
vertices, so the exact distance is a Dijkstra search on the visibility graph whose
nodes are the two endpoints and the obstacle vertices. A segment is *visible* when
it does not meet the interior of any obstacle (spec section 1: touching a boundary
or a vertex is allowed), which is the DE-9IM test ``interior(poly) ∩ interior(seg)``.

The vertex–vertex part of the graph is built once per geometry; each query adds
its two endpoints. Results are cached per unordered pair of points.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely import LineString, Polygon, STRtree

from planner.model.tolerances import PATH_TOLERANCE_KM

Point = tuple[float, float]

_INTERIORS_MEET = "T********"


class FlightGeometry:
    """Obstacle-aware distances between points of the plane.

    Parameters
    ----------
    polygons
        The obstacles, each a sequence of at least three ``(x, y)`` vertices.
    """

    def __init__(self, polygons: Sequence[Sequence[Point]]) -> None:
        self._polygons = [Polygon(p) for p in polygons]
        for poly in self._polygons:
            shapely.prepare(poly)
        self._tree = STRtree(self._polygons) if self._polygons else None
        verts = [v for p in polygons for v in p]
        self._vertices = np.array(verts, dtype=float).reshape(-1, 2)
        self._vertex_graph: np.ndarray | None = None
        self._shrunk: list[Polygon] | None = None
        self._cache: dict[tuple[Point, Point], tuple[float, tuple[Point, ...]]] = {}

    @property
    def polygons(self) -> list[Polygon]:
        return self._polygons

    # -- predicates ------------------------------------------------------------------------
    def segments_clear(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """For each segment ``starts[i] -> ends[i]``, whether it avoids every interior."""
        starts = np.asarray(starts, dtype=float).reshape(-1, 2)
        ends = np.asarray(ends, dtype=float).reshape(-1, 2)
        clear = np.ones(len(starts), dtype=bool)
        if self._tree is None or len(starts) == 0:
            return clear
        coords = np.stack([starts, ends], axis=1)
        lines = shapely.linestrings(coords)
        seg_idx, poly_idx = self._tree.query(lines)
        if len(seg_idx) == 0:
            return clear
        polys = np.asarray(self._polygons, dtype=object)[poly_idx]
        hit = shapely.relate_pattern(polys, lines[seg_idx], _INTERIORS_MEET)
        degenerate = np.all(starts[seg_idx] == ends[seg_idx], axis=1)
        hit &= ~degenerate
        clear[seg_idx[hit]] = False
        return clear

    def segment_clear(self, a: Point, b: Point) -> bool:
        """Whether the straight segment ``a -> b`` avoids every obstacle interior."""
        return bool(self.segments_clear(np.array([a]), np.array([b]))[0])

    def containing_obstacle(self, point: Point) -> int | None:
        """Index of an obstacle whose interior strictly contains ``point``, else None."""
        for i, poly in enumerate(self._polygons):
            if poly.contains(shapely.Point(point)):
                return i
        return None

    def path_incursion(self, path: Sequence[Point]) -> int | None:
        """Index of an obstacle the polyline enters (beyond the tolerance), else None."""
        if not self._polygons or len(path) < 2:
            return None
        if self._shrunk is None:
            self._shrunk = [
                p.buffer(-PATH_TOLERANCE_KM, join_style="mitre") for p in self._polygons
            ]
        line = LineString(path)
        for i, poly in enumerate(self._shrunk):
            if not poly.is_empty and poly.intersects(line):
                return i
        return None

    # -- shortest paths ----------------------------------------------------------------------
    def _vertex_visibility(self) -> np.ndarray:
        if self._vertex_graph is None:
            n = len(self._vertices)
            graph = np.full((n, n), np.inf)
            if n:
                ii, jj = np.triu_indices(n, k=1)
                clear = self.segments_clear(self._vertices[ii], self._vertices[jj])
                d = np.hypot(*(self._vertices[ii] - self._vertices[jj]).T)
                graph[ii[clear], jj[clear]] = d[clear]
                graph[jj[clear], ii[clear]] = d[clear]
            self._vertex_graph = graph
        return self._vertex_graph

    def shortest_path(self, a: Point, b: Point) -> tuple[float, tuple[Point, ...]]:
        """Length (km) and polyline of the shortest obstacle-avoiding path ``a -> b``.

        Returns ``(inf, ())`` when ``b`` cannot be reached from ``a``.
        """
        a = (float(a[0]), float(a[1]))
        b = (float(b[0]), float(b[1]))
        key = (a, b) if a <= b else (b, a)
        cached = self._cache.get(key)
        if cached is None:
            cached = self._search(*key)
            self._cache[key] = cached
        length, path = cached
        if key[0] != a:
            path = path[::-1]
        return length, path

    def distance(self, a: Point, b: Point) -> float:
        """Length in km of the shortest obstacle-avoiding path between two points."""
        return self.shortest_path(a, b)[0]

    def _search(self, a: Point, b: Point) -> tuple[float, tuple[Point, ...]]:
        if self.segment_clear(a, b):
            return math.hypot(a[0] - b[0], a[1] - b[1]), (a, b)
        verts = self._vertices
        n = len(verts)
        ends = np.array([a, b])
        # Node order: vertices 0..n-1, then a (n), then b (n+1).
        graph = np.full((n + 2, n + 2), np.inf)
        graph[:n, :n] = self._vertex_visibility()
        for k, p in enumerate(ends):
            clear = self.segments_clear(np.repeat(p[None, :], n, axis=0), verts)
            d = np.where(clear, np.hypot(*(verts - p).T), np.inf)
            graph[n + k, :n] = d
            graph[:n, n + k] = d
        dist, prev = _dijkstra(graph, source=n)
        target = n + 1
        if not math.isfinite(dist[target]):
            return math.inf, ()
        nodes = [target]
        while nodes[-1] != n:
            nodes.append(int(prev[nodes[-1]]))
        nodes.reverse()
        all_pts = np.vstack([verts, ends])
        path = tuple((float(all_pts[i][0]), float(all_pts[i][1])) for i in nodes)
        path = (a, *path[1:-1], b)
        return float(dist[target]), path


def _dijkstra(graph: np.ndarray, source: int) -> tuple[np.ndarray, np.ndarray]:
    """Dense O(n^2) Dijkstra; the graphs here have a few hundred nodes at most."""
    n = len(graph)
    dist = np.full(n, np.inf)
    prev = np.full(n, -1, dtype=int)
    done = np.zeros(n, dtype=bool)
    dist[source] = 0.0
    for _ in range(n):
        masked = np.where(done, np.inf, dist)
        u = int(np.argmin(masked))
        if not math.isfinite(masked[u]):
            break
        done[u] = True
        cand = dist[u] + graph[u]
        better = (cand < dist) & ~done
        dist[better] = cand[better]
        prev[better] = u
    return dist, prev


def polyline_length(path: Sequence[Point]) -> float:
    """Euclidean length of a polyline in km."""
    arr = np.asarray(path, dtype=float).reshape(-1, 2)
    if len(arr) < 2:
        return 0.0
    return float(np.hypot(*np.diff(arr, axis=0).T).sum())


def point_polyline_distance(point: Point, path: Sequence[Point]) -> float:
    """Distance in km from a point to the nearest point of a polyline."""
    arr = np.asarray(path, dtype=float).reshape(-1, 2)
    if len(arr) == 1:
        return math.hypot(point[0] - arr[0, 0], point[1] - arr[0, 1])
    p = np.asarray(point, dtype=float)
    a, b = arr[:-1], arr[1:]
    ab = b - a
    denom = np.einsum("ij,ij->i", ab, ab)
    t = np.where(denom > 0, np.einsum("ij,ij->i", p - a, ab) / np.where(denom > 0, denom, 1), 0)
    proj = a + np.clip(t, 0.0, 1.0)[:, None] * ab
    return float(np.min(np.hypot(*(proj - p).T)))
