"""An exact dynamic program over subsets of parking points, for one or two trucks.

Without the time balance, the best plan of a fleet of at most two trucks is found by a
labelling DP: per truck, a label ``(t, value)`` of state ``(visited set S, last stop p)``
is a route over ``S`` ending at ``p`` that departs ``p`` at ``t`` with ``value`` (its
stops' decayed rewards and delivery times); every stop runs one of its exact candidate
schedules (:mod:`planner.solvers.mip.candidates`). A label is dropped when another one of
the same state departs no later and is worth at least as much: every later stop's value
never increases with its arrival time and the route time only grows, so the dropped
label's every continuation is matched (spec: rewards fade with time, trucks never wait).
Routes are elementary by construction (``S`` is the memory of the ng-route relaxation
with the ng-set = every stop, so this is the exact set-partitioning relaxation of
``planner.bounds``, solved exactly).

Per subset, the complete routes' (route time, value) Pareto frontier then gives, for two
trucks, every split ``(S, complement)``: its best pair (the **partition bound**, exact with
the makespan term ``max(T_0, T_1)``) and its best pair that meets the time balance (a
feasible plan). The largest partition bound is an upper bound on the optimum (the balance
only removes plans); when a balanced pair reaches it, that plan is optimal. Otherwise the
partition bounds drive the exact split search (:mod:`planner.solvers.mip.splits`) and the
bound caps CP-SAT's objective (:mod:`planner.solvers.mip.cuts`). Time and memory grow as
``2^P P``: in pure Python about 0.2 s at 10, 2 s at 12 and 8-13 s at 14 parking points
(``docs/mip.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.evaluation.objective import is_balanced
from planner.model.tolerances import IMPROVE_EPS
from planner.planning.plan_data import PlanData
from planner.solvers.budget import Budget
from planner.solvers.mip.candidates import Candidates, Plan

#: Largest number of parking points the DP is run for (2^P P states).
MAX_DP_POINTS = 14
#: Masks processed between two looks at the budget.
_CHECK_EVERY = 32


def slack(score: float) -> float:
    """How far a plan may fall short of the DP's bound and still be called optimal.

    :data:`~planner.model.tolerances.IMPROVE_EPS` relative (at least absolute): far above
    the doubles' rounding of the DP's sums (about 1e-14 here), far below any real gain.
    """
    return IMPROVE_EPS * max(1.0, abs(score))


# A label: (departure time, value, parent label or None, stop, candidate index).
Label = tuple[float, float, "Label | None", int, int]
# A complete route: (route time, value, last label or None for the empty route).
Complete = tuple[float, float, Label | None]


@dataclass(frozen=True)
class SubsetBound:
    """What the DP proved for an instance of one or two trucks.

    Attributes
    ----------
    bound
        The best plan's score without the time balance: no plan scores more (up to the
        doubles' rounding, far below ``planner.model.tolerances.IMPROVE_EPS``).
    plan, plan_score
        The best plan among the frontier pairs that meets the time balance, and its score
        as the DP computed it; ``None`` when no frontier pair meets it.
    partition_bounds
        Two trucks: for each mask ``S`` (truck 0 serves ``S``, truck 1 the rest), the best
        score of any plan with that split, balance dropped.
    labels
        Labels kept over all states (the DP's size).
    """

    bound: float
    plan: Plan | None
    plan_score: float | None
    partition_bounds: dict[int, float]
    labels: int


class StopValues:
    """Each (truck, stop, candidate)'s duration and value as a function of arrival."""

    def __init__(self, data: PlanData, cands: Candidates, truck: int) -> None:
        inst = data.instance
        w, horizon = inst.objective, inst.reward_decay_horizon_min
        self.w_r, self.w_d, self.horizon = w.reward, w.delivery_time, horizon
        self.items: list[list[tuple[float, float, float, float, list[float], np.ndarray]]] = []
        for p, stop in enumerate(data.stops):
            row = []
            slope = float(np.sum(w.reward * stop.reward / horizon + w.delivery_time))
            for c in cands.of(truck, p):
                off = np.asarray(c.offsets, dtype=float)
                const = float(
                    np.sum(w.reward * stop.reward * (1.0 - off / horizon) - w.delivery_time * off)
                )
                linear_until = horizon - float(off.max()) if len(off) else np.inf
                row.append((c.duration, const, slope, linear_until, off.tolist(), stop.reward))
            self.items.append(row)

    def value(self, p: int, i: int, arrive: float) -> float:
        """Stop ``p``'s value with candidate ``i`` when the truck arrives at ``arrive``."""
        _, const, slope, linear_until, off, reward = self.items[p][i]
        if arrive <= linear_until:
            return const - slope * arrive
        total = 0.0
        for o, r in zip(off, reward, strict=True):
            c = arrive + o
            total += self.w_r * float(r) * max(0.0, 1.0 - c / self.horizon) - self.w_d * c
        return total


def _pareto(labels: list[Label]) -> list[Label]:
    """Labels no other one dominates (departs no later and is worth at least as much)."""
    labels.sort(key=lambda lab: (lab[0], -lab[1]))
    out: list[Label] = []
    for lab in labels:
        if not out or lab[1] > out[-1][1]:
            out.append(lab)
    return out


def _frontier(items: list[Complete]) -> list[Complete]:
    items.sort(key=lambda c: (c[0], -c[1]))
    out: list[Complete] = []
    for c in items:
        if not out or c[1] > out[-1][1]:
            out.append(c)
    return out


def route_frontiers(
    data: PlanData, cands: Candidates, truck: int, budget: Budget | None = None
) -> tuple[list[list[Complete]], int] | None:
    """Per mask, truck ``truck``'s complete routes' (time, value) Pareto frontier.

    Returns ``None`` when ``budget`` runs out first; else the frontiers (index = mask;
    mask 0 is the empty route) and the number of labels kept.
    """
    n_p = data.n_parking
    stops = StopValues(data, cands, truck)
    travel = data.travel.tolist()
    to_end = data.to_end[truck].tolist()
    full = (1 << n_p) - 1
    pending: dict[int, dict[int, list[Label]]] = {}
    for p in range(n_p):
        a = float(data.from_start[truck, p])
        pending[1 << p] = {
            p: [
                (a + it[0], stops.value(p, i, a), None, p, i) for i, it in enumerate(stops.items[p])
            ]
        }
    frontiers: list[list[Complete]] = [[] for _ in range(full + 1)]
    frontiers[0] = [(float(data.start_end[truck]), 0.0, None)]
    kept = 0
    for mask in range(1, full + 1):
        if mask % _CHECK_EVERY == 0 and budget is not None and budget.done():
            return None
        row = pending.pop(mask, None)
        if row is None:
            continue
        done: list[Complete] = []
        for p, labs in row.items():
            labs = _pareto(labs)
            kept += len(labs)
            done += [(lab[0] + to_end[p], lab[1], lab) for lab in labs]
            out = travel[p]
            for q in range(n_p):
                if mask >> q & 1:
                    continue
                nxt = pending.setdefault(mask | 1 << q, {}).setdefault(q, [])
                for lab in labs:
                    a = lab[0] + out[q]
                    for i, it in enumerate(stops.items[q]):
                        nxt.append((a + it[0], lab[1] + stops.value(q, i, a), lab, q, i))
        frontiers[mask] = _frontier(done)
    return frontiers, kept


def _route(end: Label | None, truck: int, choice: dict[tuple[int, int], int]) -> tuple[int, ...]:
    stops: list[int] = []
    lab = end
    while lab is not None:
        stops.append(lab[3])
        choice[(truck, lab[3])] = lab[4]
        lab = lab[2]
    return tuple(reversed(stops))


def subset_bound(
    data: PlanData, cands: Candidates, budget: Budget | None = None
) -> SubsetBound | None:
    """Run the DP (one or two trucks, exact candidates, at most :data:`MAX_DP_POINTS`).

    Returns ``None`` when it does not apply or ``budget`` runs out.
    """
    n_v, n_p = data.n_trucks, data.n_parking
    if not cands.exact or n_v not in (1, 2) or not 0 < n_p <= MAX_DP_POINTS:
        return None
    inst = data.instance
    w = inst.objective
    flight = w.flight_time * sum(float(np.sum(s.flight_min)) for s in data.stops)
    fronts: list[list[list[Complete]]] = []
    labels = 0
    for v in range(n_v):
        twin = next((u for u in range(v) if same_truck(data, cands, u, v)), None)
        if twin is not None:
            fronts.append(fronts[twin])
            continue
        got = route_frontiers(data, cands, v, budget)
        if got is None:
            return None
        fronts.append(got[0])
        labels += got[1]
    full = (1 << n_p) - 1
    if n_v == 1:
        best = max(fronts[0][full], key=lambda c: c[1] - w.makespan * c[0])
        score = best[1] - w.makespan * best[0] - flight
        choice: dict[tuple[int, int], int] = {}
        plan = Plan((_route(best[2], 0, choice),), choice)
        return SubsetBound(score, plan, score, {}, labels)
    return _two_trucks(fronts, full, flight, inst.balance_tolerance, w.makespan, labels)


def _two_trucks(
    fronts: list[list[list[Complete]]],
    full: int,
    flight: float,
    tol: float | None,
    makespan: float,
    labels: int,
) -> SubsetBound:
    """Every split's best pair (its bound) and best balanced pair (a plan)."""
    bounds: dict[int, float] = {}
    best = -np.inf
    feasible: tuple[float, Complete, Complete] | None = None
    for mask in range(full + 1):
        f0, f1 = fronts[0][mask], fronts[1][full ^ mask]
        if not f0 or not f1:
            continue
        top = -np.inf
        for c0 in f0:
            for c1 in f1:
                long, short = max(c0[0], c1[0]), min(c0[0], c1[0])
                val = c0[1] + c1[1] - makespan * long - flight
                top = max(top, val)
                if (feasible is None or val > feasible[0]) and is_balanced(long, short, tol):
                    feasible = (val, c0, c1)
        bounds[mask] = top
        best = max(best, top)
    if feasible is None:
        return SubsetBound(float(best), None, None, bounds, labels)
    choice: dict[tuple[int, int], int] = {}
    routes = (_route(feasible[1][2], 0, choice), _route(feasible[2][2], 1, choice))
    return SubsetBound(float(best), Plan(routes, choice), feasible[0], bounds, labels)


def same_truck(data: PlanData, cands: Candidates, u: int, v: int) -> bool:
    """Whether trucks ``u`` and ``v`` have the same legs and candidates (same frontiers)."""
    return (
        cands.drones[u] == cands.drones[v]
        and bool(np.array_equal(data.from_start[u], data.from_start[v]))
        and bool(np.array_equal(data.to_end[u], data.to_end[v]))
        and float(data.start_end[u]) == float(data.start_end[v])
    )
