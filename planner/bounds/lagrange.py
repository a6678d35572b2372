"""Column generation on the route relaxation: multipliers whose Lagrangian bound is low.

The master problem is the linear relaxation of "each truck runs one walk, each stop
is covered once" over the walks found so far (HiGHS via :func:`scipy.optimize.linprog`);
its duals are the multipliers ``lam`` (stops) and ``mu`` (the makespan rows) at which
the DP prices new walks. The master's value is *not* a bound (it only knows some
walks); the bound is the Lagrangian value, valid for every ``lam`` and every
``mu >= 0`` with ``sum mu <= w_m``:

``OPT <= sum_p lam_p + sum_v max_walk [value - sum_{p in walk} lam_p - mu_v T]``

because the optimal plan's routes are walks that cover each stop once and
``w_m M >= sum_v mu_v T_v``. Each iteration's value is kept if it is the lowest so far;
the prices are smoothed towards the best multipliers (Wentges 1997) so that they do
not oscillate.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog

from planner.bounds.routes import Grid, Walk, best_walks

#: Relative gap between the Lagrangian bound and the master value that stops the loop.
STOP_GAP = 1e-6
#: Weight of the best multipliers in the smoothed prices.
SMOOTHING = 0.5


@dataclass
class Master:
    """The walks found so far, per truck, and the master's penalty for an uncovered stop."""

    n_stops: int
    makespan_weight: float
    penalty: float
    walks: list[list[Walk]] = field(default_factory=list)

    def solve(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """Master value and duals ``(lam, sigma, mu)`` (signs for maximisation)."""
        n_p, n_v = self.n_stops, len(self.walks)
        cols = [(v, w) for v in range(n_v) for w in self.walks[v]]
        n_x = len(cols)
        n_var = n_x + n_p + 1  # walks, uncovered slack per stop, makespan
        cost = np.zeros(n_var)
        a_eq = np.zeros((n_p + n_v, n_var))
        a_ub = np.zeros((n_v, n_var))
        for i, (v, w) in enumerate(cols):
            cost[i] = -w.value
            for p in w.stops:
                a_eq[p, i] += 1.0
            a_eq[n_p + v, i] = 1.0
            a_ub[v, i] = w.end_min
        cost[n_x : n_x + n_p] = self.penalty
        a_eq[np.arange(n_p), n_x + np.arange(n_p)] = 1.0
        cost[-1] = self.makespan_weight
        a_ub[:, -1] = -1.0
        res = linprog(
            cost,
            A_ub=a_ub,
            b_ub=np.zeros(n_v),
            A_eq=a_eq,
            b_eq=np.ones(n_p + n_v),
            bounds=(0, None),
            method="highs",
        )
        if res.status != 0:
            raise RuntimeError(f"master LP failed: {res.message}")
        duals = -np.asarray(res.eqlin.marginals)
        mu = np.maximum(0.0, -np.asarray(res.ineqlin.marginals))
        return -float(res.fun), duals[:n_p], duals[n_p:], mu


def lagrangian_value(grid: Grid, lam: np.ndarray, mu: np.ndarray) -> tuple[float, list[list[Walk]]]:
    """The Lagrangian bound at ``(lam, mu)`` and the best walks of every truck."""
    total = float(lam.sum())
    found = []
    for v in range(len(grid.trucks)):
        z, walks = best_walks(grid, v, lam, float(mu[v]))
        total += z
        found.append(walks)
    return total, found


def feasible_mu(mu: np.ndarray, weight: float) -> np.ndarray:
    """``mu`` scaled into ``mu >= 0, sum mu <= weight`` (which the bound needs)."""
    mu = np.maximum(0.0, np.asarray(mu, dtype=float))
    total = float(mu.sum())
    if total > weight:
        mu = mu * (weight / total) if weight > 0 else np.zeros_like(mu)
    return mu


def column_generation(
    grid: Grid, master: Master, deadline: float, max_iter: int = 500
) -> tuple[float, dict[str, float]]:
    """The lowest Lagrangian bound found before ``deadline`` (``time.perf_counter``)."""
    n_p, n_v = master.n_stops, len(grid.trucks)
    w_m = master.makespan_weight
    best = np.inf
    best_lam, best_mu = np.zeros(n_p), np.zeros(n_v)
    lp_value = -np.inf
    it = 0
    alpha = 0.0
    for it in range(1, max_iter + 1):  # noqa: B007
        lp_value, lam_lp, _, mu_lp = master.solve()
        lam = alpha * best_lam + (1 - alpha) * lam_lp
        mu = feasible_mu(alpha * best_mu + (1 - alpha) * mu_lp, w_m)
        value, found = lagrangian_value(grid, lam, mu)
        if value < best:
            best, best_lam, best_mu = value, lam, mu
        added = 0
        for v in range(n_v):
            known = {(w.stops, round(w.end_min, 9)) for w in master.walks[v]}
            for w in found[v]:
                if (w.stops, round(w.end_min, 9)) not in known:
                    master.walks[v].append(w)
                    added += 1
        gap = best - lp_value
        if gap <= STOP_GAP * max(1.0, abs(best)) or time.perf_counter() > deadline:
            break
        if added == 0 and alpha == 0.0:
            break  # the DP finds no better walk at the master's own duals
        alpha = SMOOTHING if added else 0.0
    return best, {
        "iterations": it,
        "master_value": lp_value,
        "columns": float(sum(len(w) for w in master.walks)),
    }
