"""Exact search of the splits the subset DP left open, when the time balance binds.

The subset DP (:mod:`planner.solvers.mip.subsets`) bounds every split ``S`` of the parking
points between two trucks (truck 0 serves ``S``, truck 1 the rest) with its best pair of
routes *without* balance. When that best pair is unbalanced, the splits whose bound is
above the incumbent are searched here, best bound first, until the next bound is no
better than the incumbent:

1. per side, every route over its stops (every order, every candidate schedule of the
   balance-exact sets, one per distinct duration) is enumerated depth first, and a
   partial route is cut when its value plus an upper bound on its best completion
   cannot reach the incumbent together with the other side's best value;
2. the completion bound is a small backward DP over the side's subsets, exact without
   the balance: when no delivery can reach the reward horizon (the *linear* case), a
   stop's value is ``const - slope * arrival``, so completing a set ``R`` after leaving
   ``p`` at time ``t`` is worth at most ``B(R, p) - W(R) t``;
3. the two sides' surviving routes are paired, best values first, under the balance.

Only plans that cannot beat the incumbent are cut, so a finished search proves the
incumbent optimal (within :func:`~.subsets.slack`). Linear case and two trucks only;
elsewhere CP-SAT works on with the DP's cuts.
"""

from __future__ import annotations

import math

import numpy as np

from planner.evaluation.objective import is_balanced
from planner.planning.plan_data import PlanData
from planner.solvers.budget import Budget
from planner.solvers.mip.candidates import Candidates, Plan
from planner.solvers.mip.subsets import StopValues, SubsetBound, same_truck, slack

#: Search nodes between two looks at the budget.
_CHECK_EVERY = 4096
#: Most routes kept per side (memory); a search that needs more gives up, unfinished.
MAX_ROUTES = 200_000

# A complete route of one side: (route time, value, ((stop, candidate), ...)).
SideRoute = tuple[float, float, tuple[tuple[int, int], ...]]


class _OutOfTime(Exception):
    """The budget (or :data:`MAX_ROUTES`) ran out: the search is unfinished."""


def is_linear(data: PlanData, cands: Candidates) -> bool:
    """Whether no delivery of any plan can reach the reward horizon (or rewards weigh 0)."""
    inst = data.instance
    if inst.objective.reward == 0 or all(not np.any(s.reward > 0) for s in data.stops):
        return True
    offsets = [
        float(np.max(c.offsets)) for cs in cands.by_stop.values() for c in cs if len(c.offsets)
    ]
    return cands.arrive_hi + max(offsets, default=0.0) < inst.reward_decay_horizon_min


class _Side:
    """One truck's stops in a split: its value functions and completion bounds."""

    def __init__(self, data: PlanData, cands: Candidates, truck: int, stops: list[int]) -> None:
        self.data, self.truck, self.stops = data, truck, stops
        self.values = StopValues(data, cands, truck)
        items = self.values.items
        k = len(stops)
        slope = [items[p][0][2] if items[p] else 0.0 for p in stops]
        self.weight = [sum(slope[j] for j in range(k) if m >> j & 1) for m in range(1 << k)]
        travel = data.travel
        # best[m][j]: best value of serving local set m after leaving stop j at time 0;
        # best[m][k]: the same from the truck's start
        self.best = [[0.0] * (k + 1) for _ in range(1 << k)]
        for m in range(1, 1 << k):
            for j in range(k + 1):
                if j < k and m >> j & 1:
                    continue
                top = -np.inf
                for q in range(k):
                    if not m >> q & 1:
                        continue
                    p = stops[q]
                    leg = float(data.from_start[truck, p]) if j == k else float(travel[stops[j], p])
                    rest = m ^ 1 << q
                    for dur, const, sl, _, _, _ in items[p]:
                        val = const - sl * leg - self.weight[rest] * (leg + dur)
                        top = max(top, val + self.best[rest][q])
                self.best[m][j] = top

    def top(self) -> float:
        """The side's best value (no balance)."""
        return self.best[(1 << len(self.stops)) - 1][len(self.stops)]

    def routes(self, threshold: float, budget: Budget | None) -> list[SideRoute]:
        """Every route whose value may exceed ``threshold`` (depth first, cut by bounds)."""
        data, truck, stops, k = self.data, self.truck, self.stops, len(self.stops)
        items, value = self.values.items, self.values.value
        to_end = data.to_end[truck]
        out: list[SideRoute] = []
        if k == 0:
            return [(float(data.start_end[truck]), 0.0, ())]
        nodes = 0
        stack: list[tuple[int, int, float, float, tuple[tuple[int, int], ...]]]
        stack = [((1 << k) - 1, k, 0.0, 0.0, ())]
        while stack:
            rem, j, t, v, path = stack.pop()
            nodes += 1
            if nodes % _CHECK_EVERY == 0 and budget is not None and budget.done():
                raise _OutOfTime
            for q in range(k):
                if not rem >> q & 1:
                    continue
                p = stops[q]
                a = t + (
                    float(data.from_start[truck, p]) if j == k else float(data.travel[stops[j], p])
                )
                nrem = rem ^ 1 << q
                for i, it in enumerate(items[p]):
                    nv = v + value(p, i, a)
                    nt = a + it[0]
                    if nv + self.best[nrem][q] - self.weight[nrem] * nt <= threshold:
                        continue
                    if nrem == 0:
                        out.append((nt + float(to_end[p]), nv, (*path, (p, i))))
                        if len(out) > MAX_ROUTES:
                            raise _OutOfTime
                    else:
                        stack.append((nrem, q, nt, nv, (*path, (p, i))))
        return out


#: Relative gaps below the best split bound tried as targets, before the incumbent.
LEVELS = (1e-3, 1e-2, 1e-1)


def search_splits(
    data: PlanData,
    cands: Candidates,
    sub: SubsetBound,
    incumbent: float | None,
    budget: Budget | None = None,
) -> tuple[bool, Plan | None]:
    """Search the open splits for the best plan better than ``incumbent``.

    Targets just below the best split bound come first (:data:`LEVELS`): a plan found
    above a target is the optimum, since every better plan lies above it too; then the
    incumbent (or, without one, every plan: a search that finds none proves that no plan
    meets the balance). ``cands`` must be exact for the balance (one candidate per
    duration) and the case linear (:func:`is_linear`).

    Returns
    -------
    finished, plan
        ``finished`` is False when ``budget`` ran out first. Once finished, ``plan`` (in
        ``cands``' indices) is an optimal plan, or None when nothing beats ``incumbent``
        by more than the slack (no plan at all when ``incumbent`` is None).
    """
    top = max(sub.partition_bounds.values(), default=-math.inf)
    floor = -math.inf if incumbent is None else incumbent
    levels = [top - g * max(1.0, abs(top)) for g in LEVELS]
    for level in [x for x in levels if x > floor] + [floor]:
        finished, plan = _search_above(data, cands, sub, level, budget)
        if not finished or plan is not None:
            return finished, plan
    return True, None


def _search_above(
    data: PlanData, cands: Candidates, sub: SubsetBound, level: float, budget: Budget | None
) -> tuple[bool, Plan | None]:
    """The best plan worth more than ``level`` (plus the slack), or None; False: out of time."""
    full = (1 << data.n_parking) - 1
    w = data.instance.objective
    flight = w.flight_time * sum(float(np.sum(s.flight_min)) for s in data.stops)
    twins = same_truck(data, cands, 0, 1)
    best: tuple[float, SideRoute, SideRoute] | None = None
    order = sorted(sub.partition_bounds.items(), key=lambda kv: (-kv[1], kv[0]))
    for mask, bound in order:
        lim = level + slack(level) if math.isfinite(level) else -math.inf
        if bound <= lim:
            break
        if twins and mask > full ^ mask:  # the mirror split is the same problem
            continue
        sides = [
            _Side(data, cands, v, [p for p in range(data.n_parking) if (mask >> p & 1) == (v == 0)])
            for v in (0, 1)
        ]
        target = lim + flight  # in values: the flight time added back
        try:
            lists = [sides[v].routes(target - sides[1 - v].top(), budget) for v in (0, 1)]
        except _OutOfTime:
            return False, None
        pair = _best_pair(lists, target, w.makespan, data.instance.balance_tolerance)
        if pair is not None:
            level = pair[0] - flight
            best = pair
    if best is None:
        return True, None
    paths = (best[1][2], best[2][2])
    choice = {(v, p): i for v in (0, 1) for p, i in paths[v]}
    return True, Plan(tuple(tuple(p for p, _ in path) for path in paths), choice)


def _best_pair(
    lists: list[list[SideRoute]], target: float, makespan: float, tol: float | None
) -> tuple[float, SideRoute, SideRoute] | None:
    """The best balanced pair worth more than ``target`` (values; best values first)."""
    a, b = (sorted(x, key=lambda r: -r[1]) for x in lists)
    found: tuple[float, SideRoute, SideRoute] | None = None
    if not a or not b:
        return None
    for r0 in a:
        if r0[1] + b[0][1] <= target:
            break
        for r1 in b:
            if r0[1] + r1[1] <= target:
                break
            long, short = max(r0[0], r1[0]), min(r0[0], r1[0])
            val = r0[1] + r1[1] - makespan * long
            if val > target and is_balanced(long, short, tol):
                target, found = val, (val, r0, r1)
    return found
