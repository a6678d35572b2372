"""A redundant, LP-strong identity of the MIP (:class:`~planner.solvers.mip.model.MipModel`).

It adds nothing the circuit and the arrival times do not already imply, but it makes the
LP relaxation of the weighted delivery times much tighter.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from ortools.sat.python import cp_model

if TYPE_CHECKING:
    from planner.solvers.mip.model import MipModel


def add_latency_flow(mip: MipModel, wt: list[int]) -> None:
    """Redundant, LP-strong identity for ``sum_k wt_k a_k`` (a single-commodity flow).

    ``g[v, i, j]`` is the weight of the customers served at ``j`` and after on truck
    ``v``'s route; then the weighted sum of the customers' stop arrival times is
    ``sum_arcs cost g + sum_stops dur * (weight after)``, with the weight after a
    stop split by its chosen schedule so that the product stays linear.
    """
    m, data, cands, ticks = mip.model, mip.data, mip.cands, mip.ticks
    n_p = data.n_parking
    first = np.cumsum([0] + [len(s.customers) for s in data.stops])
    w_p = [sum(wt[first[p] : first[p + 1]]) for p in range(n_p)]
    total = sum(w_p)
    if total <= 0:
        return
    rhs: list[cp_model.LinearExprT] = []
    for v, arcs in enumerate(mip.arcs):
        g = {}
        mine = sum(w_p[p] * mip.x[v][p] for p in range(n_p))  # this truck's weight
        for (i, j), lit in arcs.items():
            if j == 0:
                continue
            g[(i, j)] = m.new_int_var(0, total, f"g{v}_{i}_{j}")
            m.add(g[(i, j)] <= (total - (w_p[i - 1] if i else 0)) * lit)
            m.add(g[(i, j)] >= w_p[j - 1] * lit)
            m.add(g[(i, j)] <= mine - (w_p[i - 1] * mip.x[v][i - 1] if i else 0))
            rhs.append(mip.costs[v][(i, j)] * g[(i, j)])
        for p in range(n_p):
            inflow = sum(g[(i, j)] for (i, j) in g if j == p + 1)
            outflow = sum(g[(i, j)] for (i, j) in g if i == p + 1)
            m.add(inflow - outflow == w_p[p] * mip.x[v][p])
            hs: list[cp_model.IntVar] = []
            for zi, c in zip(mip.z[(v, p)], cands.of(v, p), strict=True):
                h = m.new_int_var(0, total, f"h{v}_{p}_{len(hs)}")
                m.add(h <= total * zi)
                hs.append(h)
                rhs.append(ticks(c.duration) * h)
            m.add(outflow == sum(hs))
    m.add(sum(w_p[p] * mip.a[p] for p in range(n_p)) == sum(rhs))
