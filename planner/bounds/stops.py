"""Relaxed stop values: for each stop, a few (shortest duration, best value) levels.

A truck that arrives at stop ``p`` at time ``a`` and runs a schedule ``s`` leaves at
``a + dur(s)`` or later (padding and longer flights only add time) and earns
``sum_k g_k(a + o_k(s))`` with ``g_k(t) = w_r r_k max(0, 1 - t/H) - w_d t``. A *level*
``j`` is a pair (``duration[j]``, ``U_j(a)``) such that every schedule whose makespan
lies in ``[duration[j], duration[j+1])`` (the last level: up to the one-queue makespan)
earns at most ``U_j(a)``. Every schedule then belongs to one level whose numbers are
optimistic on both counts, which is what the route bound needs.

Why these bounds: with ``w_k = w_r r_k / H + w_d`` the value is
``R - W a - sum_k w_k o_k`` plus the clip terms ``w_r r_k max(0, (a + o_k)/H - 1)``,
which grow with ``o_k``; ``o_k <= makespan - f_k/2``. So
``U_j(a) = R - W a - LB + sum_k w_r r_k max(0, (a + d_{j+1} - f_k/2)/H - 1)`` with
``LB`` a lower bound on ``sum_k w_k o_k`` (Eastman, Even & Isaacs 1964 for parallel
machines, or the trivial ``o_k >= h + f_k/2``), and never more than every job at its
earliest offset. The shortest makespan is bounded below by CP-SAT on flight times
rounded *down* to 1e-3 min (its proven bound, even when it stops early) and by the
classic ``max(b_max, sum b / D, b_[D] + b_[D+1])``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Time resolution (min) of the integer makespan model; processing times are floored.
CP_UNIT_MIN = 1e-3
#: Levels of a stop where the reward clip can bite before the sink time.
CLIP_LEVELS = 4


@dataclass(frozen=True)
class StopBound:
    """The levels of one stop for one drone count (see the module docstring)."""

    durations: np.ndarray  # (L,) lower bounds on the stop duration, increasing
    o_max: np.ndarray  # (L, n) upper bounds on each job's delivery offset within a level
    o_min: np.ndarray  # (n,) earliest delivery offset of each job, h + f_k / 2
    reward: np.ndarray  # (n,) w_r r_k
    weight: float  # W = sum_k w_k
    offset_lb: float  # lower bound on sum_k w_k o_k
    delay: float  # w_d
    horizon: float

    def values(self, times: np.ndarray) -> np.ndarray:
        """``U_j(a)`` for every level and arrival time: shape (L, len(times))."""
        a = np.asarray(times, dtype=float)
        n_lv = len(self.durations)
        if len(self.o_min) == 0:
            return np.zeros((n_lv, len(a)))
        c_min = a[None, :] + self.o_min[:, None]  # (n, T)
        alone = (
            self.reward[:, None] * np.maximum(0.0, 1.0 - c_min / self.horizon) - self.delay * c_min
        ).sum(axis=0)
        base = float(self.reward.sum()) - self.weight * a - self.offset_lb
        out = np.empty((n_lv, len(a)))
        for j in range(n_lv):
            late = a[None, :] + self.o_max[j][:, None]
            clip = (self.reward[:, None] * np.maximum(0.0, late / self.horizon - 1.0)).sum(axis=0)
            out[j] = np.minimum(base + clip, alone)
        return out


def makespan_floor(busy: np.ndarray, drones: int) -> float:
    """The classic lower bound on the shortest makespan of ``busy`` jobs on ``drones``."""
    if len(busy) == 0:
        return 0.0
    b = np.sort(busy)[::-1]
    lb = max(float(b[0]), float(b.sum()) / drones)
    if len(b) > drones:
        lb = max(lb, float(b[drones - 1] + b[drones]))
    return lb


def makespan_bound(busy: np.ndarray, drones: int, time_limit: float) -> float:
    """A proven lower bound on the shortest makespan (CP-SAT on floored times)."""
    floor_lb = makespan_floor(busy, drones)
    if len(busy) <= drones or time_limit <= 0:
        return floor_lb
    from ortools.sat.python import cp_model

    ticks = np.floor(np.asarray(busy) / CP_UNIT_MIN).astype(np.int64)
    order = np.argsort(-ticks, kind="stable")
    ticks = ticks[order]
    n = len(ticks)
    model = cp_model.CpModel()
    top = int(ticks.sum())
    lb_ticks = int(np.ceil(makespan_floor(ticks.astype(float), drones) - 1e-9))
    cmax = model.new_int_var(min(lb_ticks, top), top, "cmax")
    x = [[model.new_bool_var(f"x{k}_{m}") for m in range(min(drones, k + 1))] for k in range(n)]
    for k in range(n):  # job k (by decreasing length) on a machine <= k: symmetry broken
        model.add_exactly_one(x[k])
    for m in range(drones):
        load = [int(ticks[k]) * x[k][m] for k in range(n) if m < len(x[k])]
        if load:
            model.add(sum(load) <= cmax)
    model.minimize(cmax)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    # deterministic work units (roughly seconds), so that the bound is reproducible
    solver.parameters.max_deterministic_time = time_limit
    status = solver.solve(model)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return floor_lb
    return max(floor_lb, float(solver.best_objective_bound) * CP_UNIT_MIN)


def offset_bound(flight: np.ndarray, h: float, drones: int, w: np.ndarray) -> float:
    """A lower bound on ``sum_k w_k o_k`` over every schedule on ``drones`` queues.

    ``o_k = C_k - f_k / 2`` with ``C_k`` the job's completion; ``C_k >= b_k`` and the
    Eastman–Even–Isaacs bound ``sum w C >= F_1 / D + (D - 1) / (2 D) sum w b``, where
    ``F_1`` is the single-queue optimum (Smith's rule).
    """
    if len(flight) == 0:
        return 0.0
    busy = flight + h
    order = np.argsort(-w / np.maximum(busy, 1e-12), kind="stable")
    single = float(np.dot(w[order], np.cumsum(busy[order])))
    wb = float(np.dot(w, busy))
    eei = single / drones + (drones - 1) / (2.0 * drones) * wb
    return max(wb, eei) - float(np.dot(w, flight)) / 2.0


def stop_bound(
    flight: np.ndarray,
    reward: np.ndarray,
    h: float,
    drones: int,
    objective: tuple[float, float],
    horizon: float,
    clip_from: float,
    time_limit: float,
    makespan: float | None = None,
) -> StopBound:
    """The levels of one stop; ``clip_from``: the latest arrival the route bound uses.

    ``objective`` is ``(w_r, w_d)``. One level suffices when no delivery can reach the
    horizon before ``clip_from`` (then every level's value is the same line).
    """
    w_r, w_d = objective
    flight = np.asarray(flight, dtype=float)
    busy = flight + h
    w = w_r * reward / horizon + w_d
    d1 = makespan_bound(busy, drones, time_limit) if makespan is None else makespan
    top = float(busy.sum())
    clipped = w_r > 0 and len(flight) > 0 and clip_from + top >= horizon and top > d1
    cuts = np.linspace(d1, top, CLIP_LEVELS + 1) if clipped else np.array([d1, top])
    o_max = np.array([cuts[j + 1] - flight / 2.0 for j in range(len(cuts) - 1)])
    return StopBound(
        durations=cuts[:-1].copy(),
        o_max=o_max.reshape(len(cuts) - 1, len(flight)),
        o_min=h + flight / 2.0,
        reward=w_r * np.asarray(reward, dtype=float),
        weight=float(w.sum()),
        offset_lb=offset_bound(flight, h, drones, w),
        delay=w_d,
        horizon=horizon,
    )
