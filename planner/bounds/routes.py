"""Inputs of the route DP (:mod:`planner.bounds.kernel`) and the walks it finds.

:func:`build_grid` turns the stop levels of :mod:`planner.bounds.stops` into the
time-indexed arrays of every truck; :func:`best_walks` runs the DP for multipliers
``lam`` (one per stop) and ``mu`` (the truck's share of the makespan weight) and
returns the best walk's value together with the walks ending at each stop, as columns
for the master problem of :mod:`planner.bounds.lagrange`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.bounds.kernel import NEG, route_dp
from planner.bounds.stops import StopBound

#: Slack subtracted before flooring a time to its bucket, against float rounding up.
FLOOR_EPS = 1e-9


@dataclass(frozen=True)
class TruckGrid:
    """The DP arrays of one truck (see :func:`planner.bounds.kernel.route_dp`)."""

    value: np.ndarray  # (T, P, L) stop value at each arrival bucket and level
    shift: np.ndarray  # (P, L, P) buckets per move
    first: np.ndarray  # (P,) first arrival bucket
    end_min: np.ndarray  # (P, L) minutes from arrival (lower bound) to the route end
    late: np.ndarray  # (P,) a stop's best value at or after the sink time
    empty_min: float  # route time with no stop
    has_zero: bool


@dataclass(frozen=True)
class Grid:
    """Bucket width, bucket count, the ng-memory moves and every truck's arrays."""

    delta: float
    n_t: int
    nxt: np.ndarray  # (P, P, M)
    trucks: tuple[TruckGrid, ...]


@dataclass(frozen=True)
class Walk:
    """A walk the DP found: stops (with repeats), its stop values and end time."""

    stops: tuple[int, ...]
    value: float
    end_min: float


def _floor(minutes: np.ndarray, delta: float) -> np.ndarray:
    return np.maximum(0, np.floor(np.asarray(minutes) / delta - FLOOR_EPS)).astype(np.int64)


def ng_moves(travel: np.ndarray, k: int) -> np.ndarray:
    """``nxt[p, q, m]``: the memory index at ``q`` after ``p -> q``, -1 if forbidden.

    Stop ``p``'s neighbourhood is itself and its ``k - 1`` nearest stops; memory index
    ``m`` stands for the bitmask ``2 m + 1`` over that list.
    """
    n_p = len(travel)
    k = max(1, min(k, n_p))
    near = [
        [p, *[int(q) for q in np.argsort(travel[p], kind="stable") if q != p][: k - 1]]
        for p in range(n_p)
    ]
    pos = [{x: i for i, x in enumerate(near[q])} for q in range(n_p)]
    n_m = 1 << (k - 1)
    nxt = np.full((n_p, n_p, n_m), -1, dtype=np.int64)
    for p in range(n_p):
        for mi in range(n_m):
            mask = 2 * mi + 1
            held = {near[p][b] for b in range(k) if mask >> b & 1}
            for q in range(n_p):
                if q in held:
                    continue
                new = 1 | sum(1 << pos[q][x] for x in held if x in pos[q])
                nxt[p, q, mi] = new >> 1
    return nxt


def truck_grid(
    bounds: list[StopBound],
    travel: np.ndarray,
    from_start: np.ndarray,
    to_end: np.ndarray,
    empty_min: float,
    delta: float,
    n_t: int,
) -> TruckGrid:
    """One truck's arrays from its stop levels (levels padded by repeating the last)."""
    n_p = len(bounds)
    n_l = max(len(b.durations) for b in bounds)
    times = np.arange(n_t) * delta
    value = np.empty((n_t, n_p, n_l))
    dur = np.empty((n_p, n_l))
    late = np.empty(n_p)
    sink_time = np.array([n_t * delta])
    for p, b in enumerate(bounds):
        vals = b.values(times)
        pad = [min(j, len(b.durations) - 1) for j in range(n_l)]
        value[:, p, :] = vals[pad].T
        dur[p] = b.durations[pad]
        late[p] = float(b.values(sink_time).max())
    shift = _floor(dur[:, :, None] + travel[:, None, :], delta)
    for p in range(n_p):
        shift[p, :, p] = n_t  # never used: a stop is always in its own memory
    return TruckGrid(
        value=value,
        shift=shift,
        first=_floor(from_start, delta),
        end_min=dur + to_end[:, None],
        late=late,
        empty_min=empty_min,
        has_zero=bool(np.any(shift == 0)),
    )


def best_walks(grid: Grid, v: int, lam: np.ndarray, mu: float) -> tuple[float, list[Walk]]:
    """The best reduced value of a walk of truck ``v``, and a best walk per last stop.

    The value counts the empty route and the sink bound; the walks are finished walks
    that never reached the sink.
    """
    tg = grid.trucks[v]
    _, pred, ends, sink = route_dp(
        tg.value, lam, tg.shift, grid.nxt, tg.first, tg.end_min, grid.delta, mu, tg.has_zero
    )
    best = -mu * tg.empty_min
    if len(lam):
        best = max(best, float(ends[:, 0].max()))
    if sink > NEG / 2:
        bonus = float(np.maximum(0.0, tg.late - lam).sum())
        best = max(best, sink + bonus - mu * grid.n_t * grid.delta)
    walks = []
    for p in range(len(lam)):
        if ends[p, 0] > NEG / 2:
            walk = _walk(grid, tg, pred, p, int(ends[p, 1]), int(ends[p, 2]), int(ends[p, 3]))
            if walk is not None:
                walks.append(walk)
    return best, walks


def _walk(
    grid: Grid, tg: TruckGrid, pred: np.ndarray, p: int, mi: int, t: int, j: int
) -> Walk | None:
    """Follow the predecessors back from a finished state (None if they loop)."""
    n_m, n_l = pred.shape[2], tg.value.shape[2]
    stops = [p]
    value = float(tg.value[t, p, j])
    end = t * grid.delta + float(tg.end_min[p, j])
    for _ in range(4 * pred.shape[1] + 4):
        code = int(pred[t, p, mi])
        if code < 0:
            ok = mi == 0 and t == int(tg.first[p])
            return Walk(tuple(reversed(stops)), value, end) if ok else None
        j = code % n_l
        prev, mi = divmod(code // n_l, n_m)
        t -= int(tg.shift[prev, j, p])
        p = prev
        stops.append(p)
        value += float(tg.value[t, p, j])
    return None


def grid_walk(grid: Grid, v: int, stops: tuple[int, ...]) -> Walk:
    """Truck ``v`` running ``stops`` on the grid at each stop's shortest level.

    Used for the master's first columns only (any column is allowed there: the bound
    comes from the DP, not from the master).
    """
    tg = grid.trucks[v]
    if not stops:
        return Walk((), 0.0, tg.empty_min)
    t = int(tg.first[stops[0]])
    value = 0.0
    for p, q in zip(stops, (*stops[1:], -1), strict=True):
        tc = min(t, grid.n_t - 1)
        value += float(tg.value[tc, p, 0])
        if q < 0:
            return Walk(stops, value, t * grid.delta + float(tg.end_min[p, 0]))
        t += int(tg.shift[p, 0, q])
    raise AssertionError("unreachable")


def sweep_routes(xy: np.ndarray, centre: np.ndarray, n_v: int, turns: int) -> list[list[list[int]]]:
    """Angular sectors of equal size, ``turns`` rotations; each sector in angle order."""
    n_p = len(xy)
    angle = np.arctan2(xy[:, 1] - centre[1], xy[:, 0] - centre[0])
    order = [int(i) for i in np.argsort(angle, kind="stable")]
    out = []
    for r in range(max(1, turns)):
        rot = order[r * n_p // max(1, turns) :] + order[: r * n_p // max(1, turns)]
        cuts = [round(i * n_p / n_v) for i in range(n_v + 1)]
        sectors = [rot[cuts[i] : cuts[i + 1]] for i in range(n_v)]
        out.append(sectors)
        out.append([s[::-1] for s in sectors])
    return out
