"""The obstacle tables of an episode, built in one compiled call when every polygon is convex.

:class:`rl.sim.geometry.Obstacles` turns the polygons into the arrays the segment and ray
kernels read: padded piece vertices, unit edge normals, each piece's extent on its own
normals, bounding boxes, and the polygons' edges. Built with numpy, that is some forty
operations on arrays of a few dozen numbers, 120-170 us per episode reset on the 2-core
machine of the docs (ad-hoc timings), most of it per-call overhead. A random layout's obstacles are
rectangles, so the common case (every polygon convex) is built here in one call, with the
arithmetic of the numpy code, operation for operation, and so the same bits
(``tests/rl/sim/test_tables.py`` compares the two). A polygon that is not convex is cut into
triangles with shapely, which only the Python path does: :func:`convex_tables` then reports
that it built nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rl.sim.kernels.cache import drop_stale_caches
from rl.sim.kernels.geometry import EPS

drop_stale_caches()


@njit(cache=True, inline="always")
def piece_end(flat: np.ndarray, s: int, e: int) -> int:
    """End of polygon ``flat[s:e]`` as a piece: its last vertex dropped when it closes the
    polygon (``np.allclose`` to the first, in plain floats). The one rule for both paths:
    :func:`rl.sim.geometry.convex_pieces` calls it too."""
    if e - s > 1:
        ax, ay, bx, by = flat[s, 0], flat[s, 1], flat[e - 1, 0], flat[e - 1, 1]
        if abs(ax - bx) <= 1e-8 + 1e-5 * abs(bx) and abs(ay - by) <= 1e-8 + 1e-5 * abs(by):
            return e - 1
    return e


@njit(cache=True, inline="always")
def is_convex(flat: np.ndarray, s: int, e: int) -> bool:
    """Whether every turn around polygon ``flat[s:e]`` has one sign (turns within 1e-12,
    collinear ones, ignored); :func:`rl.sim.geometry.convex_pieces` calls it too."""
    k = e - s
    all_pos, all_neg = True, True
    for i in range(k):
        i1, i2 = s + (i + 1) % k, s + (i + 2) % k
        d0x, d0y = flat[i1, 0] - flat[s + i, 0], flat[i1, 1] - flat[s + i, 1]
        d1x, d1y = flat[i2, 0] - flat[i1, 0], flat[i2, 1] - flat[i1, 1]
        c = d0x * d1y - d0y * d1x
        if abs(c) > 1e-12:
            all_pos = all_pos and c > 0
            all_neg = all_neg and c < 0
    return all_pos or all_neg


@njit(cache=True, inline="always")
def _lo(acc: float, x: float) -> float:
    """numpy's ``min`` step: on a tie the later value (so also the sign of a zero)."""
    return acc if acc < x else x


@njit(cache=True, inline="always")
def _hi(acc: float, x: float) -> float:
    """numpy's ``max`` step: on a tie the later value."""
    return acc if acc > x else x


@njit(cache=True)
def convex_tables(flat: np.ndarray, offsets: np.ndarray) -> tuple:  # type: ignore[type-arg]
    """The obstacle tables of polygons ``flat[offsets[j]:offsets[j + 1]]``, or nothing.

    Returns ``(built, verts, normals, valid, pmin, pmax, box, edge_start, edge_vec,
    edge_box)`` as :class:`rl.sim.geometry.Obstacles` defines them; ``built`` is False (and
    the arrays empty) when a polygon is not convex or has fewer than three vertices as a
    piece, which the Python path handles.
    """
    n_poly = offsets.shape[0] - 1
    ends = np.empty(n_poly, dtype=np.int64)
    vmax = 0
    ok = n_poly > 0
    for j in range(n_poly):
        s = offsets[j]
        ends[j] = piece_end(flat, s, offsets[j + 1])
        k = ends[j] - s
        vmax = max(vmax, k)
        ok = ok and k >= 3 and is_convex(flat, s, ends[j])
    if not ok:
        z2, z4, z22 = np.zeros((0, 2)), np.zeros((0, 4)), np.zeros((0, 0, 2))
        z0 = np.zeros((0, 0))
        return False, z22, z22, np.zeros((0, 0), np.bool_), z0, z0, z4, z2, z2, z4
    verts, normals, valid, pmin, pmax, box = _piece_tables(flat, offsets, ends, vmax)
    edge_start, edge_vec, edge_box = _edge_tables(flat, offsets)
    return True, verts, normals, valid, pmin, pmax, box, edge_start, edge_vec, edge_box


@njit(cache=True)
def _piece_tables(flat: np.ndarray, offsets: np.ndarray, ends: np.ndarray, vmax: int) -> tuple:  # type: ignore[type-arg]
    """Padded vertices, unit edge normals (which are real), each piece's extent on its own
    normals, boxes shrunk by the tolerance: :func:`rl.sim.geometry._piece_tables`."""
    n_poly = offsets.shape[0] - 1
    verts = np.zeros((n_poly, vmax, 2))
    normals = np.zeros((n_poly, vmax, 2))
    valid = np.zeros((n_poly, vmax), dtype=np.bool_)
    pmin, pmax = np.empty((n_poly, vmax)), np.empty((n_poly, vmax))
    box = np.empty((n_poly, 4))
    for p in range(n_poly):
        s, k = offsets[p], ends[p] - offsets[p]
        for v in range(vmax):  # padding repeats the last vertex, its successor too
            q = s + min(v, k - 1)
            r = s + ((v + 1) % k if v < k else k - 1)
            verts[p, v, 0], verts[p, v, 1] = flat[q, 0], flat[q, 1]
            ex, ey = flat[r, 0] - flat[q, 0], flat[r, 1] - flat[q, 1]
            length = math.hypot(-ey, ex)
            if v < k and length > 1e-12:
                valid[p, v] = True
                normals[p, v, 0], normals[p, v, 1] = -ey / length, ex / length
        for a in range(vmax):  # each piece's vertices on each of its own normals
            lo, hi = np.inf, -np.inf
            for v in range(vmax):
                # einsum adds the products into a zeroed output: 0.0 + ..., so a zero
                # projection is +0.0 (an axis without a normal gives only zeros)
                x = 0.0 + verts[p, v, 0] * normals[p, a, 0] + verts[p, v, 1] * normals[p, a, 1]
                lo, hi = _lo(lo, x), _hi(hi, x)
            pmin[p, a], pmax[p, a] = lo, hi
        lox, loy, hix, hiy = np.inf, np.inf, -np.inf, -np.inf
        for v in range(vmax):
            lox, hix = _lo(lox, verts[p, v, 0]), _hi(hix, verts[p, v, 0])
            loy, hiy = _lo(loy, verts[p, v, 1]), _hi(hiy, verts[p, v, 1])
        box[p, 0], box[p, 1], box[p, 2], box[p, 3] = lox + EPS, loy + EPS, hix - EPS, hiy - EPS
    return verts, normals, valid, pmin, pmax, box


@njit(cache=True)
def _edge_tables(flat: np.ndarray, offsets: np.ndarray) -> tuple:  # type: ignore[type-arg]
    """Each polygon edge's start, vector and box: :func:`rl.sim.geometry._edge_tables`.
    Every vertex starts one edge, a closing vertex's zero-length one too."""
    n_edges = flat.shape[0]
    edge_start, edge_vec = np.empty((n_edges, 2)), np.empty((n_edges, 2))
    edge_box = np.empty((n_edges, 4))
    for j in range(offsets.shape[0] - 1):
        s, e = offsets[j], offsets[j + 1]
        for v in range(s, e):
            w = v + 1 if v + 1 < e else s
            ax, ay, bx, by = flat[v, 0], flat[v, 1], flat[w, 0], flat[w, 1]
            edge_start[v, 0], edge_start[v, 1] = ax, ay
            edge_vec[v, 0], edge_vec[v, 1] = bx - ax, by - ay
            edge_box[v, 0], edge_box[v, 1] = _lo(ax, bx), _lo(ay, by)
            edge_box[v, 2], edge_box[v, 3] = _hi(ax, bx), _hi(ay, by)
    return edge_start, edge_vec, edge_box
