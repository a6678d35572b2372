"""Vectorised obstacle geometry for the environment (numpy only, no shapely per step).

Obstacles are split into convex pieces (a convex polygon is its own piece; a non-convex one
is cut into constrained-Delaunay triangles once, with shapely). A segment *enters* an
obstacle when it meets the interior of a piece; touching a boundary or a vertex is allowed,
as in the spec. The test is the separating-axis theorem, batched over segments x pieces.

:class:`Geodesics` gives exact obstacle-aware distances from many points to fixed targets:
the shortest path bends only at obstacle vertices, so with the vertex-to-target distances
``D`` precomputed once, ``geo(x, t) = min(|x t| if visible, min_v |x v| + D[v, t])``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from scipy.sparse.csgraph import csgraph_from_dense, shortest_path
from shapely import Polygon

Point = tuple[float, float]
_EPS = 1e-9


def _is_convex(poly: np.ndarray) -> bool:
    d = np.roll(poly, -1, axis=0) - poly
    cross = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    cross = cross[np.abs(cross) > 1e-12]
    return bool(np.all(cross > 0) or np.all(cross < 0))


def convex_pieces(polygons: Sequence[Sequence[Point]]) -> list[np.ndarray]:
    """Convex pieces (each an ``(k, 2)`` vertex array) covering the obstacle polygons."""
    pieces: list[np.ndarray] = []
    for poly in polygons:
        arr = np.asarray(poly, dtype=float).reshape(-1, 2)
        if len(arr) > 1 and np.allclose(arr[0], arr[-1]):
            arr = arr[:-1]
        if _is_convex(arr):
            pieces.append(arr)
            continue
        tris = shapely.constrained_delaunay_triangles(Polygon(arr))
        for tri in shapely.get_parts(tris):
            pieces.append(np.asarray(tri.exterior.coords, dtype=float)[:3])
    return pieces


class Obstacles:
    """Obstacle polygons prepared for batched segment and ray queries.

    Parameters
    ----------
    polygons
        Obstacle polygons, each a sequence of ``(x, y)`` vertices.
    """

    def __init__(self, polygons: Sequence[Sequence[Point]]) -> None:
        self.polygons = [np.asarray(p, dtype=float).reshape(-1, 2) for p in polygons]
        pieces = convex_pieces(polygons)
        self._concave = [p for p in self.polygons if not _is_convex(p)]
        self.n_pieces = len(pieces)
        vmax = max((len(p) for p in pieces), default=3)
        verts = np.zeros((self.n_pieces, vmax, 2))
        normals = np.zeros((self.n_pieces, vmax, 2))
        valid = np.zeros((self.n_pieces, vmax), dtype=bool)
        for i, p in enumerate(pieces):
            k = len(p)
            verts[i, :k] = p
            verts[i, k:] = p[-1]  # padding repeats a real vertex: projections unchanged
            edge = np.roll(p, -1, axis=0) - p
            nrm = np.stack([-edge[:, 1], edge[:, 0]], axis=1)
            length = np.hypot(nrm[:, 0], nrm[:, 1])
            ok = length > 1e-12
            normals[i, :k][ok] = nrm[ok] / length[ok, None]
            valid[i, :k] = ok
        self._verts = verts
        self._normals = normals
        self._valid = valid
        proj = np.einsum("pvd,pkd->pkv", verts, normals)  # piece vertices on each own axis
        self._pmin = proj.min(axis=2)
        self._pmax = proj.max(axis=2)
        edges = [np.stack([p, np.roll(p, -1, axis=0)], axis=1) for p in self.polygons]
        self.edges = np.concatenate(edges) if edges else np.zeros((0, 2, 2))
        self.vertices = np.concatenate(self.polygons) if self.polygons else np.zeros((0, 2))
        lo = self._verts.min(axis=1) if self.n_pieces else np.zeros((0, 2))
        hi = self._verts.max(axis=1) if self.n_pieces else np.zeros((0, 2))
        self._lo_x, self._lo_y = lo[:, 0] + _EPS, lo[:, 1] + _EPS
        self._hi_x, self._hi_y = hi[:, 0] - _EPS, hi[:, 1] - _EPS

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
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if a.shape != b.shape:
            a, b = np.broadcast_arrays(a, b)
        shape = a.shape[:-1]
        if self.n_pieces == 0:
            return np.zeros(shape, dtype=bool)
        a2 = a.reshape(-1, 2)
        b2 = b.reshape(-1, 2)
        s_lo = np.minimum(a2, b2)
        s_hi = np.maximum(a2, b2)
        # Bounding boxes first: only overlapping (segment, piece) pairs are tested.
        box = (
            (s_lo[:, None, 0] < self._hi_x)
            & (s_lo[:, None, 1] < self._hi_y)
            & (s_hi[:, None, 0] > self._lo_x)
            & (s_hi[:, None, 1] > self._lo_y)
        )
        si, pi = np.nonzero(box)
        hit = np.zeros(len(a2), dtype=bool)
        if len(si) == 0:
            return hit.reshape(shape)
        sa, sb = a2[si], b2[si]
        nrm = self._normals[pi]  # (Q, V, 2)
        pa = np.einsum("qd,qvd->qv", sa, nrm)
        pb = np.einsum("qd,qvd->qv", sb, nrm)
        smin, smax = np.minimum(pa, pb), np.maximum(pa, pb)
        sep = (smax <= self._pmin[pi] + _EPS) | (self._pmax[pi] <= smin + _EPS)
        sep &= self._valid[pi]
        separated = sep.any(axis=1)
        d = sb - sa
        m = np.stack([-d[:, 1], d[:, 0]], axis=1)
        ml = np.hypot(m[:, 0], m[:, 1])
        okm = ml > 1e-12
        m = np.where(okm[:, None], m / np.where(okm, ml, 1.0)[:, None], 0.0)
        pv = np.einsum("qvd,qd->qv", self._verts[pi], m)
        c = np.einsum("qd,qd->q", sa, m)
        sep_m = okm & ((pv.max(axis=1) <= c + _EPS) | (pv.min(axis=1) >= c - _EPS))
        enter = ~(separated | sep_m)
        hit[si[enter]] = True
        if self._concave:
            # A segment along an internal diagonal of a triangulated polygon touches its
            # triangles only on their boundaries: its midpoint is strictly inside, though.
            hit |= self._strictly_inside_concave(0.5 * (a2 + b2))
        return hit.reshape(shape)

    def _strictly_inside_concave(self, pts: np.ndarray) -> np.ndarray:
        inside = np.zeros(len(pts), dtype=bool)
        for poly in self._concave:
            lo, hi = poly.min(axis=0), poly.max(axis=0)
            cand = np.nonzero(np.all((pts > lo + _EPS) & (pts < hi - _EPS), axis=1))[0]
            if len(cand) == 0:
                continue
            q = pts[cand][:, None, :]
            p0, p1 = poly[None], np.roll(poly, -1, axis=0)[None]
            crosses = ((p0[..., 1] > q[..., 1]) != (p1[..., 1] > q[..., 1])) & (
                q[..., 0]
                < p0[..., 0]
                + (q[..., 1] - p0[..., 1])
                * (p1[..., 0] - p0[..., 0])
                / np.where(p1[..., 1] != p0[..., 1], p1[..., 1] - p0[..., 1], 1.0)
            )
            odd = crosses.sum(axis=1) % 2 == 1
            e = p1 - p0
            el = np.maximum(np.einsum("...d,...d->...", e, e), 1e-24)
            tt = np.clip(np.einsum("...d,...d->...", q - p0, e) / el, 0.0, 1.0)
            near = np.hypot(*(p0 + tt[..., None] * e - q).transpose(2, 0, 1)).min(axis=1)
            inside[cand] |= odd & (near > 1e-7)
        return inside

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point lies strictly inside an obstacle."""
        pts = np.asarray(points, dtype=float)
        return self.segments_enter(pts, pts)

    def rays(self, origins: np.ndarray, dirs: np.ndarray, max_km: float) -> np.ndarray:
        """Distance along each ray ``origins[i] + t dirs[j]`` to the first obstacle edge.

        Returns an ``(n, r)`` array, capped at ``max_km``.
        """
        n, r = len(origins), len(dirs)
        out = np.full((n, r), max_km)
        if len(self.edges) == 0 or n == 0:
            return out
        p = self.edges[:, 0]  # (E, 2)
        e = self.edges[:, 1] - p
        o = origins[:, None, None, :]
        d = dirs[None, :, None, :]
        denom = d[..., 0] * e[None, None, :, 1] - d[..., 1] * e[None, None, :, 0]
        w = p[None, None] - o  # (n, 1, E, 2)
        t = (w[..., 0] * e[None, None, :, 1] - w[..., 1] * e[None, None, :, 0]) / np.where(
            np.abs(denom) > 1e-12, denom, np.inf
        )
        u = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / np.where(
            np.abs(denom) > 1e-12, denom, np.inf
        )
        ok = (t >= 0) & (u >= 0) & (u <= 1) & (np.abs(denom) > 1e-12)
        t = np.where(ok, t, np.inf).min(axis=2)
        return np.minimum(out, t)


class Geodesics:
    """Exact obstacle-aware distances from arbitrary points to fixed targets.

    Parameters
    ----------
    obstacles
        The prepared obstacles.
    targets
        ``(t, 2)`` target points (customers, truck), all outside obstacle interiors.
    """

    def __init__(self, obstacles: Obstacles, targets: np.ndarray) -> None:
        self.obstacles = obstacles
        self.targets = np.asarray(targets, dtype=float).reshape(-1, 2)
        verts = obstacles.vertices
        if len(verts):
            inside = obstacles.contains(verts)
            verts = verts[~inside]
        self.vertices = verts
        nv, nt = len(verts), len(self.targets)
        nodes = np.concatenate([verts, self.targets])
        dist = np.hypot(*(nodes[:, None, :] - nodes[None, :, :]).transpose(2, 0, 1))
        blocked = obstacles.segments_enter(nodes[:, None, :], nodes[None, :, :])
        graph = np.where(blocked, np.inf, dist)
        np.fill_diagonal(graph, 0.0)
        if nv:
            full = shortest_path(csgraph_from_dense(graph, null_value=np.inf), method="D")
            self.vt = full[:nv, nv:]  # vertex -> target
            self.tt = full[nv:, nv:]
        else:
            self.vt = np.zeros((0, nt))
            self.tt = graph[nv:, nv:]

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
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        n = len(pts)
        tg = self.targets
        nt, nv = len(tg), len(self.vertices)
        ends = [
            np.broadcast_to(tg[None], (n, nt, 2)),
            np.broadcast_to(self.vertices[None], (n, nv, 2)),
        ]
        ne = 0
        if extra is not None:
            ends.append(extra)
            ne = extra.shape[1]
        allends = np.concatenate(ends, axis=1)
        blocked = self.obstacles.segments_enter(pts[:, None, :], allends)
        vis_t = ~blocked[:, :nt]
        rel_t = tg[None, :, :] - pts[:, None, :]
        d_t = np.hypot(rel_t[..., 0], rel_t[..., 1])
        dist = np.where(vis_t, d_t, np.inf)
        way = rel_t
        if nv:
            vis_v = ~blocked[:, nt : nt + nv]
            rel_v = self.vertices[None, :, :] - pts[:, None, :]
            d_v = np.hypot(rel_v[..., 0], rel_v[..., 1])
            d_v = np.where(vis_v & (d_v > 1e-9), d_v, np.inf)
            via = d_v[:, :, None] + self.vt[None, :, :]  # (n, v, t)
            best = via.argmin(axis=1)
            via_d = np.take_along_axis(via, best[:, None, :], axis=1)[:, 0, :]
            use_v = via_d < dist - 1e-12
            dist = np.where(use_v, via_d, dist)
            way_v = np.take_along_axis(rel_v, best[:, :, None], axis=1)
            way = np.where(use_v[..., None], way_v, rel_t)
        norm = np.hypot(way[..., 0], way[..., 1])
        direction = np.where(norm[..., None] > 1e-12, way / np.maximum(norm, 1e-12)[..., None], 0.0)
        return dist, direction, blocked[:, nt + nv : nt + nv + ne]
