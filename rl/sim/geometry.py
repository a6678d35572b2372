"""Obstacle geometry for the environment (compiled kernels per step, shapely only at setup).

Obstacles are split into convex pieces (a convex polygon is its own piece; a non-convex one
is cut into constrained-Delaunay triangles once, with shapely). A segment *enters* an
obstacle when it meets the interior of a piece; touching a boundary or a vertex is allowed,
as in the spec. The test is the separating-axis theorem (:func:`rl.sim.kernels.geometry.enters`).

:class:`Geodesics` gives exact obstacle-aware distances from many points to fixed targets:
the shortest path bends only at obstacle vertices, so with the vertex-to-target distances
``D`` precomputed once, ``geo(x, t) = min(|x t| if visible, min_v |x v| + D[v, t])``.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np
import shapely
from shapely import Polygon

from rl.sim.kernels import geometry as kernels
from rl.sim.kernels import graph as kernels_graph
from rl.sim.kernels import tables as kernels_tables

Point = tuple[float, float]
_EPS = kernels.EPS


@functools.cache
def _next(k: int) -> np.ndarray:
    """Index of each vertex's successor around a ``k``-gon (``np.roll(range(k), -1)``)."""
    out = np.append(np.arange(1, k), 0) if k else np.zeros(0, dtype=int)
    out.flags.writeable = False  # shared by every call
    return out


def convex_pieces(
    polygons: Sequence[Sequence[Point]],
) -> tuple[list[np.ndarray], list[bool]]:
    """Convex pieces (each an ``(k, 2)`` vertex array) covering the obstacle polygons, and
    per polygon whether it was concave (cut into triangles)."""
    pieces: list[np.ndarray] = []
    concave: list[bool] = []
    for poly in polygons:
        arr = np.ascontiguousarray(poly, dtype=float).reshape(-1, 2)
        # the closing-vertex and convexity rules of the compiled path, called, not copied
        arr = arr[: kernels_tables.piece_end(arr, 0, len(arr))]
        convex = bool(kernels_tables.is_convex(arr, 0, len(arr)))
        concave.append(not convex)
        if convex:
            pieces.append(arr)
            continue
        tris = shapely.constrained_delaunay_triangles(Polygon(arr))
        for tri in shapely.get_parts(tris):
            pieces.append(np.asarray(tri.exterior.coords, dtype=float)[:3])
    return pieces, concave


def _piece_tables(pieces: list[np.ndarray]) -> tuple[np.ndarray, ...]:
    """Padded vertices, unit edge normals (and which are real), each piece's extent on its
    own normals and its bounding box shrunk by the tolerance (only overlapping pieces are
    tested), of convex ``pieces``; the numpy path (see :mod:`rl.sim.kernels.tables`)."""
    n = len(pieces)
    vmax = max((len(p) for p in pieces), default=3)
    verts = np.zeros((n, vmax, 2))
    succ = np.zeros((n, vmax, 2))  # each vertex's successor (padding: itself)
    real = np.zeros((n, vmax), dtype=bool)
    for i, p in enumerate(pieces):
        k = len(p)
        verts[i, :k] = p
        verts[i, k:] = p[-1]  # padding repeats a real vertex: projections unchanged
        succ[i, :k] = p[_next(k)]
        succ[i, k:] = p[-1]
        real[i, :k] = True
    edge = succ - verts
    nrm = np.stack([-edge[..., 1], edge[..., 0]], axis=-1)
    length = np.hypot(nrm[..., 0], nrm[..., 1])
    valid = real & (length > 1e-12)
    normals = np.where(valid[..., None], nrm / np.where(valid, length, 1.0)[..., None], 0.0)
    proj = np.einsum("pvd,pkd->pkv", verts, normals)  # piece vertices on each own axis
    lo = verts.min(axis=1) if n else np.zeros((0, 2))
    hi = verts.max(axis=1) if n else np.zeros((0, 2))
    box = np.column_stack([lo + _EPS, hi - _EPS]) if n else np.zeros((0, 4))
    return verts, normals, valid, proj.min(axis=2), proj.max(axis=2), box


def _edge_tables(
    polygons: list[np.ndarray], vertices: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each polygon edge's start, vector and bounding box (one gather for all polygons)."""
    successors: list[np.ndarray] = []
    start = 0
    for p in polygons:
        successors.append(_next(len(p)) + start)
        start += len(p)
    ends = vertices[np.concatenate(successors)] if successors else np.zeros((0, 2))
    edges = np.stack([vertices, ends], axis=1)
    ebox = np.concatenate([edges.min(axis=1), edges.max(axis=1)], axis=1).reshape(-1, 4)
    return edges[:, 0], edges[:, 1] - edges[:, 0], ebox


class Obstacles:
    """Obstacle polygons prepared for batched segment and ray queries.

    Parameters
    ----------
    polygons
        Obstacle polygons, each a sequence of ``(x, y)`` vertices.
    """

    def __init__(self, polygons: Sequence[Sequence[Point]]) -> None:
        self.polygons = [np.asarray(p, dtype=float).reshape(-1, 2) for p in polygons]
        self.vertices = np.concatenate(self.polygons) if self.polygons else np.zeros((0, 2))
        offsets = np.cumsum([0, *(len(p) for p in self.polygons)], dtype=np.int64)
        # Every polygon convex (a random layout's rectangles): one compiled call, same bits.
        built, *tables = kernels_tables.convex_tables(self.vertices, offsets)
        if built:
            verts, normals, valid, pmin, pmax, box, start, vec, ebox = tables
            cverts, coff = np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
            self.n_pieces = len(verts)
        else:
            pieces, is_concave = convex_pieces(polygons)
            self.n_pieces = len(pieces)
            verts, normals, valid, pmin, pmax, box = _piece_tables(pieces)
            start, vec, ebox = _edge_tables(self.polygons, self.vertices)
            # Concave as cut into pieces (a closing vertex repeating the first one dropped:
            # kept, its zero-length edge hid the turn at the first vertex).
            concave = [p for p, cut in zip(self.polygons, is_concave, strict=True) if cut]
            cverts = np.concatenate(concave) if concave else np.zeros((0, 2))
            coff = (np.cumsum([0, *(len(p) for p in concave)], dtype=np.int64) if concave
                    else np.zeros(0, dtype=np.int64))  # fmt: skip
        #: Everything :func:`rl.sim.kernels.geometry.enters` needs, as contiguous arrays.
        self.geom = tuple(
            np.ascontiguousarray(x) for x in (verts, normals, valid, pmin, pmax, box, cverts, coff)
        )
        self.edge_start = np.ascontiguousarray(start)
        self.edge_vec = np.ascontiguousarray(vec)
        self.edge_box = np.ascontiguousarray(ebox)

    def segments_enter(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether each segment ``a[i] -> b[i]`` meets an obstacle interior.

        Parameters
        ----------
        a, b
            Arrays of shape ``(..., 2)`` (broadcast together).

        Returns
        -------
        numpy.ndarray
            Boolean array of the broadcast shape without the last axis.
        """
        a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
        shape = a.shape[:-1]
        a2 = np.ascontiguousarray(a.reshape(-1, 2))
        b2 = np.ascontiguousarray(b.reshape(-1, 2))
        return np.asarray(kernels.segments_enter(a2, b2, self.geom)).reshape(shape)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point lies strictly inside an obstacle."""
        pts = np.asarray(points, dtype=float)
        return self.segments_enter(pts, pts)

    def rays(self, origins: np.ndarray, dirs: np.ndarray, max_km: float) -> np.ndarray:
        """Distance along each ray ``origins[i] + t dirs[j]`` to the first obstacle edge.

        Returns an ``(n, r)`` array, capped at ``max_km``.
        """
        o = np.ascontiguousarray(origins, dtype=float).reshape(-1, 2)
        d = np.ascontiguousarray(dirs, dtype=float).reshape(-1, 2)
        return np.asarray(
            kernels.rays(o, d, self.edge_start, self.edge_vec, self.edge_box, float(max_km))
        )


def pushed_out(polygons: Sequence[np.ndarray], clearance_km: float) -> np.ndarray:
    """Every polygon vertex moved ``clearance_km`` clear of both its edges, outwards along the
    bisector of their outward normals (at most ``10 * clearance_km`` for a sharp spike).

    These are the corners a flight with that clearance turns around: the segments between
    them run ``clearance_km`` from the walls, where the exact corners are touched."""
    out = []
    for poly in polygons:
        sign = 1.0 if _signed_area(poly) > 0 else -1.0  # counter-clockwise: normals (ey, -ex)
        edge = np.roll(poly, -1, axis=0) - poly  # edge i runs from vertex i to vertex i + 1
        normal = sign * np.column_stack([edge[:, 1], -edge[:, 0]])
        normal /= np.maximum(np.hypot(normal[:, 0], normal[:, 1]), 1e-12)[:, None]
        both = normal + np.roll(normal, 1, axis=0)  # the two edges meeting at each vertex
        sq = np.maximum((both * both).sum(axis=1), 0.04)  # |n1 + n2|^2 = 4 cos^2(half angle)
        out.append(poly + both * (2.0 * clearance_km / sq)[:, None])
    return np.concatenate(out) if out else np.zeros((0, 2))


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


class Geodesics:
    """Exact obstacle-aware distances from arbitrary points to fixed targets.

    Parameters
    ----------
    obstacles
        The prepared obstacles.
    targets
        ``(t, 2)`` target points (customers, truck), all outside obstacle interiors.
    clearance_km
        Paths turn around the corners pushed this far out (:func:`pushed_out`), so that they
        keep this clearance from the walls; 0 (the default) gives the exact shortest paths,
        which touch the corners.
    """

    def __init__(
        self, obstacles: Obstacles, targets: np.ndarray, clearance_km: float = 0.0
    ) -> None:
        self.obstacles = obstacles
        self.targets = np.asarray(targets, dtype=float).reshape(-1, 2)
        verts = obstacles.vertices
        if clearance_km > 0.0:
            verts = pushed_out(obstacles.polygons, clearance_km)
        if len(verts):
            inside = obstacles.contains(verts)
            verts = verts[~inside]
        self.vertices = verts
        nv, nt = len(verts), len(self.targets)
        nodes = np.concatenate([verts, self.targets])
        graph = kernels_graph.visibility_graph(nodes, obstacles.geom)
        self._graph = graph
        if nv and nt:
            # Dijkstra from the vertices and the last target (all rows), and from every
            # other target only until the last one is settled (``to_last``): the rows the
            # simulation reads, each bit for bit that of the all-pairs search.
            sources = np.concatenate([np.arange(nv), np.arange(nv, nv + nt - 1), [nv + nt - 1]])
            stop = np.full(len(sources), -1, dtype=np.int64)
            stop[nv : nv + nt - 1] = nv + nt - 1
            rows = kernels_graph.shortest_paths_from(graph, sources.astype(np.int64), stop)
            self.vt = rows[:nv, nv:]  # vertex -> target
            #: Geodesic km from the last target (the truck, in the simulation) to each target.
            self.from_last = rows[-1, nv:]
            #: Geodesic km from each target to the last one.
            self.to_last = np.append(rows[nv : nv + nt - 1, nv + nt - 1], 0.0)
        else:
            self.vt = np.zeros((0, nt))
            tt = graph[nv:, nv:]
            self.from_last = tt[-1] if nt else np.zeros(0)
            self.to_last = tt[:, -1] if nt else np.zeros(0)
        self.tv = np.ascontiguousarray(self.vt.T)  # target-major copy for the kernels

    @functools.cached_property
    def tt(self) -> np.ndarray:
        """``(t, t)`` geodesic km between every pair of targets (all-pairs Dijkstra, on first
        use: the simulation needs only :attr:`from_last` and :attr:`to_last`)."""
        nv = len(self.vertices)
        if not nv:
            return self._graph[nv:, nv:]
        return kernels_graph.shortest_paths(self._graph)[nv:, nv:]

    def query(
        self, points: np.ndarray, extra: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Geodesic distance and first-waypoint unit direction from each point to each target.

        Parameters
        ----------
        points
            ``(n, 2)`` query points.
        extra
            Optional ``(n, e, 2)`` end points of more segments from each point, tested in
            the same batch (the env's candidate moves).

        Returns
        -------
        dist : numpy.ndarray
            ``(n, t)`` distances in km (``inf`` when unreachable).
        direction : numpy.ndarray
            ``(n, t, 2)`` unit vectors towards the first waypoint (zero at the target).
        extra_blocked : numpy.ndarray
            ``(n, e)`` whether each extra segment enters an obstacle.
        """
        pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
        n = len(pts)
        ext = np.zeros((n, 0, 2)) if extra is None else np.ascontiguousarray(extra, dtype=float)
        dist = np.empty((n, len(self.targets)))
        direction = np.empty((n, len(self.targets), 2))
        blocked = np.empty((n, ext.shape[1]), dtype=bool)
        kernels.geodesics(
            pts, ext, self.targets, self.vertices, self.tv, self.obstacles.geom,
            dist, direction, blocked,
        )  # fmt: skip
        return dist, direction, blocked
