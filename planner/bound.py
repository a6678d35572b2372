"""Upper bounds on the optimal score, for instances too large to solve to optimality.

The relaxation: every stop is reached at its earliest possible time (the truck's direct
drive from its start) and runs its best schedule for that arrival, independently of
the others; every customer's value never increases with time, so this over-estimates
each stop's contribution. The makespan is bounded below by the longest single-stop
round trip, the longest direct start-to-end drive and the average work per truck.
Flight time is a constant (shortest sorties). The time balance is dropped. Closed
form; valid for every instance (tests compare it with brute force).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from planner.instance import Instance
from planner.plan import PlanData

if TYPE_CHECKING:
    from planner.solvers.mip_candidates import Candidates


def relaxation_bound(data: PlanData, cands: Candidates | None = None) -> float:
    """The earliest-arrival relaxation bound (see the module docstring).

    Parameters
    ----------
    data
        The instance's planning data.
    cands
        Exact candidate schedules (:func:`planner.solvers.mip_candidates.build_candidates`);
        when None or not exact, each job is assumed to start at the truck's arrival,
        which is weaker but always valid.
    """
    inst = data.instance
    w = inst.objective
    h = inst.drone.handling_min
    horizon = inst.reward_decay_horizon_min
    use = cands is not None and cands.exact
    total = 0.0
    flight = 0.0
    min_dur = []
    for p, stop in enumerate(data.stops):
        flight += float(np.sum(stop.flight_min))
        best = -np.inf
        best_dur = np.inf
        for v in range(data.n_trucks):
            a = float(data.from_start[v, p])
            if use:
                assert cands is not None
                scheds = cands.of(v, p)
                offs = [s.offsets for s in scheds]
                best_dur = min(best_dur, min(s.duration for s in scheds))
            else:
                offs = [h + stop.flight_min / 2.0]
                n_d = max(1, int(data.drones[v]))
                busy = np.sort(stop.flight_min + h)[::-1]
                best_dur = min(best_dur, float(busy[0]) if len(busy) else 0.0)
                best_dur = min(best_dur, float(busy.sum()) / n_d)
            for o in offs:
                c = a + np.asarray(o)
                val = w.reward * np.sum(stop.reward * np.maximum(0.0, 1.0 - c / horizon))
                val -= w.delivery_time * np.sum(c)
                best = max(best, float(val))
        total += best if len(stop.customers) else 0.0
        min_dur.append(0.0 if not len(stop.customers) else best_dur)
    return total - w.makespan * makespan_lower_bound(data, min_dur) - w.flight_time * flight


def makespan_lower_bound(data: PlanData, min_dur: list[float]) -> float:
    """A lower bound on ``max_n T_n`` from per-stop minimum durations."""
    lb = float(data.start_end.max()) if data.n_trucks else 0.0
    n_p = data.n_parking
    work = 0.0
    for p in range(n_p):
        trip = float(np.min(data.from_start[:, p] + data.to_end[:, p])) + min_dur[p]
        lb = max(lb, trip)
        into = float(data.from_start[:, p].min())
        if n_p > 1:
            into = min(into, float(np.delete(data.travel[:, p], p).min()))
        work += min_dur[p] + into
    return max(lb, work / max(1, data.n_trucks))


def score_upper_bound(instance: Instance, time_limit: float = 10.0, seed: int = 0) -> float:
    """The tighter of the relaxation bound and the MIP's proven bound.

    Parameters
    ----------
    instance
        A validated instance.
    time_limit
        Seconds for the MIP; ``0`` gives the relaxation bound alone.
    """
    from planner.solvers.mip import solve_mip
    from planner.solvers.mip_candidates import build_candidates

    started = time.perf_counter()
    data = instance.planning
    cands = build_candidates(data)
    bound = relaxation_bound(data, cands)
    left = time_limit - (time.perf_counter() - started)
    if left > 0.1:
        result = solve_mip(instance, time_limit=left, seed=seed, params={})
        if result.bound is not None:
            bound = min(bound, result.bound)
    return bound
