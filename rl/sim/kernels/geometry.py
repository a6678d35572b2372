"""Compiled geometry kernels of the environment: segment tests, rays and geodesic queries.

Each simulation step asks hundreds of tiny geometric questions (does this move enter an
obstacle, which target is visible from which drone); as numpy array expressions each one costs
a few microseconds of call overhead, so they are plain loops compiled with numba instead
(``cache=True``: compiled once per machine, then loaded from ``__pycache__``).

The obstacle geometry travels as one tuple ``geom`` of arrays built by
:class:`rl.sim.geometry.Obstacles` (its ``geom`` attribute). The arithmetic follows the numpy
formulation it replaced operation by operation, so results are bit-identical: the shipped
policies see exactly the observations they were trained on.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.model.tolerances import PATH_TOLERANCE_KM
from rl.sim.kernels.cache import drop_stale_caches

#: Tolerance of the separating-axis and inside tests (km): touching is not entering.
EPS = 1e-9
#: Tolerance of a continuous move's obstacle test (km): a move that reaches into an obstacle
#: by less is not blocked. It is the planner's rule for flown paths
#: (:data:`planner.model.tolerances.PATH_TOLERANCE_KM`, 1 mm), so that every move the
#: simulation lets a drone fly passes the evaluator's path check. A policy's command is
#: float32 and may blend waypoint directions: a drone rounding a corner misses the exact
#: vertex by micrometres, which :data:`EPS` alone counted as hitting the obstacle.
GRAZE_KM = PATH_TOLERANCE_KM


drop_stale_caches()


@njit(cache=True)
def inside_concave(qx: float, qy: float, cverts: np.ndarray, coff: np.ndarray) -> bool:
    """Whether ``(qx, qy)`` lies strictly inside one of the concave polygons.

    ``cverts`` holds the polygons' vertices one after another, polygon ``j`` being
    ``cverts[coff[j]:coff[j + 1]]``. Even-odd crossing rule; a point within ``1e-7`` km of
    the boundary is not inside.
    """
    for j in range(len(coff) - 1):
        s, e = coff[j], coff[j + 1]
        lox, loy, hix, hiy = np.inf, np.inf, -np.inf, -np.inf
        for v in range(s, e):
            lox, hix = min(lox, cverts[v, 0]), max(hix, cverts[v, 0])
            loy, hiy = min(loy, cverts[v, 1]), max(hiy, cverts[v, 1])
        if not (qx > lox + EPS and qy > loy + EPS and qx < hix - EPS and qy < hiy - EPS):
            continue
        crossings = 0
        near = np.inf
        for v in range(s, e):
            w = v + 1 if v + 1 < e else s
            p0x, p0y, p1x, p1y = cverts[v, 0], cverts[v, 1], cverts[w, 0], cverts[w, 1]
            den = p1y - p0y if p1y != p0y else 1.0
            if ((p0y > qy) != (p1y > qy)) and qx < p0x + (qy - p0y) * (p1x - p0x) / den:
                crossings += 1
            ex, ey = p1x - p0x, p1y - p0y
            el = max(ex * ex + ey * ey, 1e-24)
            tt = min(max(((qx - p0x) * ex + (qy - p0y) * ey) / el, 0.0), 1.0)
            near = min(near, math.hypot(p0x + tt * ex - qx, p0y + tt * ey - qy))
        if crossings % 2 == 1 and near > 1e-7:
            return True
    return False


#: :func:`segments_from` builds the pieces' view cones for calls with at least this many ends.
CONE_MIN_ENDS = 4
#: Relative angular margin (radians, squared below) of the cone test: only ends this far
#: outside a piece's cone skip its exact test, far beyond floating-point error.
CONE_MARGIN = 1e-7
_NO_CONES = np.zeros((0, 5))


@njit(cache=True)
def _cones(
    ax: float, ay: float, verts: np.ndarray, valid: np.ndarray, box: np.ndarray
) -> np.ndarray:
    """``(pieces, 5)``: the extreme vertex directions ``d_lo, d_hi`` of each convex piece seen
    from ``a`` and a flag (1.0) when ``a`` lies clearly outside the piece's box, so that the
    piece fills a cone narrower than a half-plane (else 0.0: no cone, always the exact test).
    """
    out = np.zeros((box.shape[0], 5))
    for p in range(box.shape[0]):
        if (
            box[p, 0] - 1e-6 <= ax <= box[p, 2] + 1e-6
            and box[p, 1] - 1e-6 <= ay <= box[p, 3] + 1e-6
        ):
            continue
        lox, loy, hix, hiy, first = 0.0, 0.0, 0.0, 0.0, True
        for v in range(verts.shape[1]):
            if not valid[p, v]:
                continue
            dx, dy = verts[p, v, 0] - ax, verts[p, v, 1] - ay
            if first:
                lox, loy, hix, hiy, first = dx, dy, dx, dy, False
                continue
            if lox * dy - loy * dx < 0.0:  # d is clockwise of d_lo
                lox, loy = dx, dy
            if hix * dy - hiy * dx > 0.0:  # d is counter-clockwise of d_hi
                hix, hiy = dx, dy
        out[p, 0], out[p, 1], out[p, 2], out[p, 3], out[p, 4] = lox, loy, hix, hiy, 1.0
    return out


@njit(cache=True, inline="always")
def _outside_cone(cone: np.ndarray, ux: float, uy: float, uu: float) -> bool:
    """Whether direction ``u`` (``uu = |u|^2``) lies clearly outside the cone ``d_lo .. d_hi``."""
    m2 = CONE_MARGIN * CONE_MARGIN * uu
    c1 = cone[0] * uy - cone[1] * ux
    if c1 < 0.0 and c1 * c1 > m2 * (cone[0] * cone[0] + cone[1] * cone[1]):
        return True
    c2 = ux * cone[3] - uy * cone[2]
    return c2 < 0.0 and c2 * c2 > m2 * (cone[2] * cone[2] + cone[3] * cone[3])


@njit(cache=True, inline="always")
def _sat_hit(
    p: int,
    ax: float,
    ay: float,
    bx: float,
    by: float,
    verts: np.ndarray,
    normals: np.ndarray,
    valid: np.ndarray,
    pmin: np.ndarray,
    pmax: np.ndarray,
    eps: float = EPS,
) -> bool:
    """Separating-axis test of the segment ``a -> b`` against convex piece ``p``: the piece's
    edge normals, then the segment's own normal; True when no axis separates them (by more
    than ``-eps``: an overlap up to ``eps`` counts as touching)."""
    for v in range(verts.shape[1]):
        if not valid[p, v]:
            continue
        nx, ny = normals[p, v, 0], normals[p, v, 1]
        pa, pb = ax * nx + ay * ny, bx * nx + by * ny
        if max(pa, pb) <= pmin[p, v] + eps or pmax[p, v] <= min(pa, pb) + eps:
            return False
    mx, my = -(by - ay), bx - ax
    ml = math.hypot(mx, my)
    if ml > 1e-12:
        mx, my = mx / ml, my / ml
        c = ax * mx + ay * my
        lo, hi = np.inf, -np.inf
        for v in range(verts.shape[1]):
            pv = verts[p, v, 0] * mx + verts[p, v, 1] * my
            lo, hi = min(lo, pv), max(hi, pv)
        if hi <= c + eps or lo >= c - eps:
            return False
    return True


@njit(cache=True)
def segments_from(
    ax: float,
    ay: float,
    ends: np.ndarray,
    geom: tuple,  # type: ignore[type-arg]
    out: np.ndarray,
    eps: float = EPS,
) -> None:
    """Whether each segment ``a -> ends[j]`` meets the interior of an obstacle (``out[j]``),
    touching within ``eps`` not counted.

    Separating-axis test (:func:`_sat_hit`) against every convex piece whose bounding box
    it overlaps, then, for triangulated concave polygons, whether its midpoint is strictly
    inside (a segment along an internal diagonal touches its triangles only on their
    boundaries). One origin and many ends per call, piece by piece over all ends (the
    piece's box stays in registers); ends already blocked skip the later pieces. With many
    ends, each piece's cone as seen from ``a`` is built once (:func:`_cones`) and ends
    clearly outside it skip the separating-axis test, which would find the same
    separation: the answers are those of testing every piece.
    """
    verts, normals, valid, pmin, pmax, box, cverts, coff = geom
    ne = ends.shape[0]
    for j in range(ne):
        out[j] = False
    cones = _cones(ax, ay, verts, valid, box) if ne >= CONE_MIN_ENDS else _NO_CONES
    for p in range(box.shape[0]):
        b0, b1, b2, b3 = box[p, 0], box[p, 1], box[p, 2], box[p, 3]
        cone = p < cones.shape[0] and cones[p, 4] > 0.0
        for j in range(ne):
            if out[j]:
                continue
            bx, by = ends[j, 0], ends[j, 1]
            if not (
                min(ax, bx) < b2 and min(ay, by) < b3 and max(ax, bx) > b0 and max(ay, by) > b1
            ):
                continue
            ux, uy = bx - ax, by - ay
            if cone and _outside_cone(cones[p], ux, uy, ux * ux + uy * uy):
                continue
            out[j] = _sat_hit(p, ax, ay, bx, by, verts, normals, valid, pmin, pmax, eps)
    if len(coff) > 1 and box.shape[0] > 0:
        for j in range(ne):
            if not out[j]:
                out[j] = inside_concave(
                    0.5 * (ax + ends[j, 0]), 0.5 * (ay + ends[j, 1]), cverts, coff
                )


@njit(cache=True)
def enters(ax: float, ay: float, bx: float, by: float, geom: tuple, eps: float = EPS) -> bool:  # type: ignore[type-arg]
    """Whether the single segment ``a -> b`` meets an obstacle interior (:func:`segments_from`)."""
    end = np.empty((1, 2))
    end[0, 0], end[0, 1] = bx, by
    out = np.empty(1, dtype=np.bool_)
    segments_from(ax, ay, end, geom, out, eps)
    return out[0]


@njit(cache=True)
def segments_enter(a: np.ndarray, b: np.ndarray, geom: tuple) -> np.ndarray:  # type: ignore[type-arg]
    """:func:`segments_from` for each segment ``a[i] -> b[i]`` of two ``(N, 2)`` arrays.

    Runs of segments sharing their start (as from a broadcast) go in one call.
    """
    out = np.zeros(a.shape[0], dtype=np.bool_)
    i = 0
    while i < a.shape[0]:
        j = i + 1
        while j < a.shape[0] and a[j, 0] == a[i, 0] and a[j, 1] == a[i, 1]:
            j += 1
        segments_from(a[i, 0], a[i, 1], b[i:j], geom, out[i:j])
        i = j
    return out


@njit(cache=True)
def rays_from(
    ox: float,
    oy: float,
    dirs: np.ndarray,
    p: np.ndarray,
    e: np.ndarray,
    ebox: np.ndarray,
    max_km: float,
    out: np.ndarray,
    near: np.ndarray,
) -> None:
    """Distance along each ray ``o + t dirs[r]`` to the first edge ``p[j] -> p[j] + e[j]``.

    ``out[r]`` is capped at ``max_km``. Edges whose box ``ebox[j]`` (lo x, lo y, hi x,
    hi y) lies farther than ``max_km * |d|`` from the origin on an axis cannot be hit
    within the cap, so only the others are intersected; ``near`` is a scratch buffer of
    one entry per edge.
    """
    reach = 0.0
    for r in range(dirs.shape[0]):
        reach = max(reach, math.hypot(dirs[r, 0], dirs[r, 1]))
    reach = max_km * reach * (1.0 + 1e-9) + 1e-12
    m = 0
    for j in range(p.shape[0]):
        if (ebox[j, 0] <= ox + reach and ebox[j, 2] >= ox - reach
                and ebox[j, 1] <= oy + reach and ebox[j, 3] >= oy - reach):  # fmt: skip
            near[m] = j
            m += 1
    for r in range(dirs.shape[0]):
        dx, dy = dirs[r, 0], dirs[r, 1]
        best = np.inf
        for q in range(m):
            j = near[q]
            den = dx * e[j, 1] - dy * e[j, 0]
            if not abs(den) > 1e-12:
                continue
            wx, wy = p[j, 0] - ox, p[j, 1] - oy
            t = (wx * e[j, 1] - wy * e[j, 0]) / den
            u = (wx * dy - wy * dx) / den
            if t >= 0 and u >= 0 and u <= 1:
                best = min(best, t)
        out[r] = min(max_km, best)


@njit(cache=True)
def rays(
    origins: np.ndarray,
    dirs: np.ndarray,
    p: np.ndarray,
    e: np.ndarray,
    ebox: np.ndarray,
    max_km: float,
) -> np.ndarray:
    """``(n, r)`` :func:`rays_from` of every origin."""
    out = np.empty((origins.shape[0], dirs.shape[0]))
    near = np.empty(p.shape[0], dtype=np.int64)
    for i in range(origins.shape[0]):
        rays_from(origins[i, 0], origins[i, 1], dirs, p, e, ebox, max_km, out[i], near)
    return out


@njit(cache=True, inline="always")
def hypot(x: float, y: float) -> float:
    """``math.hypot(x, y)``, bit for bit, at about half the cost of the libm call.

    glibc's hypot (2.35+: Borges' correction of ``sqrt(ax^2 + ay^2)``, without FMA on
    x86-64), inlined; arguments outside ``1e-150 .. 1e150`` (zero, NaN, infinities, extreme
    magnitudes) still go to libm. Checked equal to ``math.hypot`` on 22 million pairs from
    1e-8 to 100 km (tests/rl/sim/test_kernels.py keeps a sample).
    """
    ax, ay = abs(x), abs(y)
    if ax < ay:
        ax, ay = ay, ax
    if not ax <= 1e150 or ay < 1e-150:
        return math.hypot(x, y)
    if ay <= ax * 5.551115123125783e-17:  # 2**-54
        return ax + ay
    h = math.sqrt(ax * ax + ay * ay)
    if h <= 2.0 * ay:
        delta = h - ay
        t1 = ax * (2.0 * delta - ax)
        t2 = (delta - 2.0 * (ax - ay)) * delta
    else:
        delta = h - ax
        t1 = 2.0 * delta * (ax - 2.0 * ay)
        t2 = (4.0 * delta - ay) * ay + delta * delta
    return h - (t1 + t2) / (2.0 * h)


@njit(cache=True, inline="always")
def _length(x: float, y: float, fast: bool) -> float:
    """``|(x, y)|``: :func:`hypot` (``math.hypot``'s bits), or with ``fast`` the plain square
    root (see :func:`geodesic_row`)."""
    return math.sqrt(x * x + y * y) if fast else hypot(x, y)


@njit(cache=True, inline="always")
def _visible_vertices(
    px: float,
    py: float,
    verts: np.ndarray,
    geom: tuple,  # type: ignore[type-arg]
    vis: np.ndarray,
    d_v: np.ndarray,
    blocked_v: np.ndarray,
    fast: bool,
) -> int:
    """List the vertices visible from ``p`` (``vis``) with their distances (``d_v``), those
    within 1e-9 km left out; returns how many."""
    segments_from(px, py, verts, geom, blocked_v)
    n_vis = 0
    for v in range(verts.shape[0]):
        if blocked_v[v]:
            continue
        dv = _length(verts[v, 0] - px, verts[v, 1] - py, fast)
        if dv > 1e-9:
            vis[n_vis], d_v[n_vis] = v, dv
            n_vis += 1
    return n_vis


@njit(cache=True)
def geodesic_row(
    px: float,
    py: float,
    targets: np.ndarray,
    verts: np.ndarray,
    tv: np.ndarray,
    geom: tuple,  # type: ignore[type-arg]
    dist: np.ndarray,
    way: np.ndarray,
    vis: np.ndarray,
    d_v: np.ndarray,
    blocked_v: np.ndarray,
    blocked_t: np.ndarray,
    fast: bool = False,
) -> None:
    """Geodesic distance ``dist (t,)`` and waypoint direction ``way (t, 2)`` from one point.

    The shortest path bends only at obstacle vertices, so it is the straight segment when
    the target is visible, else the best visible vertex ``v`` plus the precomputed
    ``tv[target, v]`` (target-major: the scan over vertices reads contiguous memory).
    ``vis``, ``d_v``, ``blocked_v`` (one entry per vertex) and
    ``blocked_t`` (one per target) are scratch buffers. The vertices are tested only when a
    target is hidden: from open ground every target is often in sight.

    ``fast`` measures lengths as ``sqrt(x * x + y * y)`` instead of ``math.hypot`` (about 9x
    faster here, within an ulp of it): the continuous action set uses it; the discrete ones
    keep hypot, so that their recorded episodes and shipped policies see the same bits.
    """
    segments_from(px, py, targets, geom, blocked_t)
    n_vis = -1  # the visible vertices are listed when the first hidden target needs them
    for t in range(targets.shape[0]):
        if blocked_t[t] and n_vis < 0:
            n_vis = _visible_vertices(px, py, verts, geom, vis, d_v, blocked_v, fast)
        wx, wy = targets[t, 0] - px, targets[t, 1] - py
        d, norm = np.inf, -1.0
        if not blocked_t[t]:
            d = norm = _length(wx, wy, fast)
        # A visible target is reached straight: a detour via a vertex is longer by the
        # triangle inequality (far beyond the 1e-12 margin), so only hidden targets scan
        # the vertices; invisible vertices add inf and never win, so only the visible ones
        # are scanned; ties go to the lowest vertex index, as in an argmin.
        best, via, d_best = -1, np.inf, 0.0
        for q in range(n_vis if blocked_t[t] else 0):
            x = d_v[q] + tv[t, vis[q]]
            if x < via:
                best, via, d_best = vis[q], x, d_v[q]
        if best >= 0 and via < d - 1e-12:
            d, norm = via, d_best  # the waypoint is that vertex, d_best away
            wx, wy = verts[best, 0] - px, verts[best, 1] - py
        dist[t] = d
        if norm < 0:
            norm = _length(wx, wy, fast)
        if norm > 1e-12:
            way[t, 0], way[t, 1] = wx / norm, wy / norm
        else:
            way[t, 0], way[t, 1] = 0.0, 0.0


@njit(cache=True)
def geodesics(
    pts: np.ndarray,
    extra: np.ndarray,
    targets: np.ndarray,
    verts: np.ndarray,
    tv: np.ndarray,
    geom: tuple,  # type: ignore[type-arg]
    dist: np.ndarray,
    way: np.ndarray,
    extra_blocked: np.ndarray,
) -> None:
    """:func:`geodesic_row` from each of ``pts (n, 2)``, written into ``dist (n, t)`` and
    ``way (n, t, 2)``; ``extra_blocked (n, e)`` tells whether ``pts[i] -> extra[i, j]``
    enters an obstacle."""
    nv = verts.shape[0]
    vis, d_v = np.empty(nv, dtype=np.int64), np.empty(nv)
    blocked_v, blocked_t = np.empty(nv, dtype=np.bool_), np.empty(targets.shape[0], dtype=np.bool_)
    for i in range(pts.shape[0]):
        px, py = pts[i, 0], pts[i, 1]
        geodesic_row(
            px, py, targets, verts, tv, geom, dist[i], way[i], vis, d_v, blocked_v, blocked_t
        )
        segments_from(px, py, extra[i], geom, extra_blocked[i])
