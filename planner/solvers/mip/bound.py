"""Upper bounds on the optimal score, for instances too large to solve to optimality.

The relaxation: every stop is reached at its earliest possible time and runs its best
schedule for that arrival; every customer's value never increases with time, so this
over-estimates each stop's contribution. The earliest time is the larger of the truck's
direct drive from its start and, for the stop in position ``j`` of a route, the first leg
plus the ``j - 1`` smallest (shortest schedule + shortest leg out) sums; positions are
assigned to stops by a linear assignment (each position of each truck holds one stop).
The makespan is bounded below by the longest single-stop round trip, the longest direct
start-to-end drive and the average work per truck. Flight time is a constant (shortest
sorties). The time balance is dropped. Closed form plus one assignment problem; valid for
every instance (tests compare it with brute force).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import linear_sum_assignment

from planner.planning.plan_data import PlanData

if TYPE_CHECKING:
    from planner.solvers.mip.candidates import Candidates


def relaxation_bound(data: PlanData, cands: Candidates | None = None) -> float:
    """The earliest-arrival relaxation bound (see the module docstring).

    Parameters
    ----------
    data
        The instance's planning data.
    cands
        Exact candidate schedules (:func:`planner.solvers.mip.candidates.build_candidates`);
        when None or not exact, each job is assumed to start at the truck's arrival,
        which is weaker but always valid.
    """
    inst = data.instance
    w = inst.objective
    h = inst.drone.handling_min
    horizon = inst.reward_decay_horizon_min
    use = cands is not None and cands.exact
    n_v, n_p = data.n_trucks, data.n_parking
    flight = float(sum(np.sum(s.flight_min) for s in data.stops))
    offs: dict[tuple[int, int], np.ndarray] = {}  # (v, p) -> (candidates, jobs)
    dmin = np.zeros((n_v, n_p))
    for p, stop in enumerate(data.stops):
        for v in range(n_v):
            if use:
                assert cands is not None
                scheds = cands.of(v, p)
                offs[(v, p)] = np.array([s.offsets for s in scheds]).reshape(len(scheds), -1)
                dmin[v, p] = min(s.duration for s in scheds)
            else:
                offs[(v, p)] = (h + stop.flight_min / 2.0).reshape(1, -1)
                busy = stop.flight_min + h
                n_d = max(1, int(data.drones[v]))
                dmin[v, p] = max(float(busy.max()), float(busy.sum()) / n_d) if len(busy) else 0.0

    def value(v: int, p: int, a: float) -> float:
        stop = data.stops[p]
        if not len(stop.customers):
            return 0.0
        c = a + offs[(v, p)]
        val = w.reward * (stop.reward * np.maximum(0.0, 1.0 - c / horizon)).sum(axis=1)
        return float(np.max(val - w.delivery_time * c.sum(axis=1)))

    # every stop at its truck's direct-drive time, independently
    alone = sum(
        max(value(v, p, float(data.from_start[v, p])) for v in range(n_v)) for p in range(n_p)
    )
    total = alone
    if n_p:
        # the j-th stop of a truck waits for j - 1 earlier stops, each at least its shortest
        # schedule plus its shortest leg out: positions assigned to stops (linear assignment)
        out = np.array([np.delete(data.travel[q], q).min() if n_p > 1 else 0.0 for q in range(n_p)])
        gain = np.zeros((n_p, n_v * n_p))
        for v in range(n_v):
            steps = np.sort(dmin[v] + out)
            early = float(data.from_start[v].min()) + np.concatenate([[0.0], np.cumsum(steps)[:-1]])
            for p in range(n_p):
                for j in range(n_p):
                    a = max(float(early[j]), float(data.from_start[v, p]))
                    gain[p, v * n_p + j] = value(v, p, a)
        rows, cols = linear_sum_assignment(gain, maximize=True)
        total = min(alone, float(gain[rows, cols].sum()))
    min_dur = [float(dmin[:, p].min()) if len(data.stops[p].customers) else 0.0 for p in range(n_p)]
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
