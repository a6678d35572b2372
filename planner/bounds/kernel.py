"""The route DP: the best relaxed route of one truck for given multipliers (numba).

States are (stop ``p``, ng-memory ``m``, time bucket ``t``): the truck is at ``p``, has
arrived at time ``t * delta`` or later, and its ng-memory (Baldacci, Mingozzi & Roberti
2011) is ``m``, a bitmask over the ``K`` stops nearest to ``p`` (bit 0: ``p`` itself).
A move ``p -> q`` is allowed when ``q`` is not in the memory; the new memory keeps the
old one's stops that are near ``q``, plus ``q``. Every elementary route is such a walk,
so the best walk bounds the best route.

Times only ever round *down*: a move from bucket ``t`` with stop level ``j`` lands in
bucket ``t + shift[p, j, q]`` with ``shift = floor((duration_j + travel) / delta)``, so
the bucket time stays a lower bound of the true arrival, and stop values (which never
increase with time) are read at the bucket time. Moves that land at or after the last
bucket go to a *sink*: from there, each stop ``q`` can add at most
``max(0, late[q] - lam[q])`` once (a true route visits it once), ``late`` being its
value at the sink time. Zero shifts stay in their bucket; they are relaxed ``P`` rounds
per bucket, which bounds every true route (at most ``P`` stops) and stays finite.
"""

from __future__ import annotations

import numba
import numpy as np

NEG = -1e300


@numba.njit(cache=True)
def _zero_moves(
    f: np.ndarray,
    pred: np.ndarray,
    value: np.ndarray,
    lam: np.ndarray,
    shift: np.ndarray,
    nxt: np.ndarray,
    t: int,
) -> None:
    """Relax the moves that stay in bucket ``t``, once over every state."""
    n_p, n_m = f.shape[1], f.shape[2]
    n_l = value.shape[2]
    for p in range(n_p):
        for mi in range(n_m):
            base = f[t, p, mi]
            if base <= NEG:
                continue
            for j in range(n_l):
                g = base + value[t, p, j] - lam[p]
                for q in range(n_p):
                    if shift[p, j, q] != 0:
                        continue
                    m2 = nxt[p, q, mi]
                    if m2 >= 0 and g > f[t, q, m2] + 1e-12:
                        f[t, q, m2] = g
                        pred[t, q, m2] = (p * n_m + mi) * n_l + j


@numba.njit(cache=True)
def _dominated(run: np.ndarray, p: int, mi: int, base: float) -> bool:
    """Whether an earlier state at ``p`` with a sub-memory is at least as good."""
    s = mi
    while True:
        if run[p, s] >= base:
            return True
        if s == 0:
            return False
        s = (s - 1) & mi


@numba.njit(cache=True)
def route_dp(
    value: np.ndarray,
    lam: np.ndarray,
    shift: np.ndarray,
    nxt: np.ndarray,
    first: np.ndarray,
    end_min: np.ndarray,
    delta: float,
    mu: float,
    has_zero: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Best walk values: ``(f, pred, ends, sink)``.

    ``value[t, p, j]``: stop value at level ``j`` arriving in bucket ``t``;
    ``shift[p, j, q]``: buckets from ``p`` (level ``j``) to ``q`` (or ``>= n_t``);
    ``nxt[p, q, m]``: the memory index at ``q``, or -1 when ``q`` is in memory ``m``;
    ``first[p]``: the first arrival bucket; ``end_min[p, j]``: minutes from arrival
    to the route's end. ``ends[p]`` is the best finished route whose last stop is ``p``:
    (value, memory, bucket, level); ``sink`` the best value sent to the sink.

    A state is skipped when an earlier one at the same stop with a sub-memory is at
    least as good: everything it could still do, the earlier one can do no worse
    (values never increase with time, and a smaller memory forbids less).
    """
    n_t, n_p, n_l = value.shape
    n_m = nxt.shape[2]
    f = np.full((n_t, n_p, n_m), NEG)
    pred = np.full((n_t, n_p, n_m), -1, dtype=np.int32)
    run = np.full((n_p, n_m), NEG)
    ends = np.full((n_p, 4), NEG)
    sink = NEG
    for p in range(n_p):
        if first[p] < n_t:
            f[first[p], p, 0] = 0.0
        else:
            sink = max(sink, 0.0)
    for t in range(n_t):
        if has_zero:
            for _ in range(n_p):
                _zero_moves(f, pred, value, lam, shift, nxt, t)
        for p in range(n_p):
            for mi in range(n_m):
                base = f[t, p, mi]
                if base <= NEG or _dominated(run, p, mi, base):
                    continue
                run[p, mi] = base
                for j in range(n_l):
                    g = base + value[t, p, j] - lam[p]
                    e = g - mu * (t * delta + end_min[p, j])
                    if e > ends[p, 0]:
                        ends[p, 0] = e
                        ends[p, 1] = mi
                        ends[p, 2] = t
                        ends[p, 3] = j
                    for q in range(n_p):
                        s = shift[p, j, q]
                        m2 = nxt[p, q, mi]
                        if s == 0 or m2 < 0:
                            continue
                        t2 = t + s
                        if t2 >= n_t:
                            sink = max(sink, g)
                        elif g > f[t2, q, m2] + 1e-12:
                            f[t2, q, m2] = g
                            pred[t2, q, m2] = (p * n_m + mi) * n_l + j
    return f, pred, ends, sink
