"""Candidate stop schedules for the MIP, plans in candidate indices, float re-timing."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.evaluation.objective import is_balanced, weighted_score
from planner.model.solution import Solution
from planner.planning.plan_data import PlanData
from planner.planning.scheduling import (
    Queues,
    StopSchedule,
    candidate_schedules,
    make_schedule,
    schedule_times,
)
from planner.solvers.budget import Budget


@dataclass(frozen=True)
class Candidates:
    """Schedules per (drone count, parking point) and the greedy's LPT one among them."""

    by_stop: dict[tuple[int, int], list[StopSchedule]]
    default_index: dict[tuple[int, int], int]
    drones: tuple[int, ...]
    exact: bool
    arrive_hi: float
    route_hi: float

    def of(self, truck: int, p: int) -> list[StopSchedule]:
        return self.by_stop[(self.drones[truck], p)]


@dataclass(frozen=True)
class Plan:
    """Routes (parking-point indices per truck) and each stop's candidate index."""

    routes: tuple[tuple[int, ...], ...]
    choice: dict[tuple[int, int], int]

    def queues(self, cands: Candidates) -> dict[tuple[int, int], Queues]:
        return {(v, p): cands.of(v, p)[i].queues for (v, p), i in self.choice.items()}


class CandidatesUnfinished(Exception):
    """The budget ran out before every stop's candidates were built."""


def build_candidates(
    data: PlanData, *, same_duration: bool | None = None, budget: Budget | None = None
) -> Candidates:
    """Exact candidate schedules of every stop for every drone count in the fleet.

    ``same_duration`` (default: whenever a time balance binds two or more trucks) keeps
    one best schedule per distinct duration instead of the Pareto set only, because a
    longer stop may be what lets a short route meet the balance.

    Raises
    ------
    CandidatesUnfinished
        When ``budget`` runs out between two stops (large stops take a while: seconds
        on paper-m), so that the MIP keeps its time limit.
    """
    inst = data.instance
    w = inst.objective
    h = inst.drone.handling_min
    n_p = data.n_parking
    busy = [float(np.sum(s.flight_min + h)) for s in data.stops]
    out_max = [
        max(float(data.travel[p].max()) if n_p > 1 else 0.0, float(data.to_end[:, p].max()))
        for p in range(n_p)
    ]
    first = float(data.from_start.max()) if n_p else 0.0
    arrive_hi = first + sum(busy) + sum(out_max)
    route_hi = max(arrive_hi, float(data.start_end.max()))
    same = inst.balance_tolerance is not None and data.n_trucks >= 2
    same = same if same_duration is None else same_duration
    drones = tuple(int(d) for d in data.drones)
    by_stop: dict[tuple[int, int], list[StopSchedule]] = {}
    default: dict[tuple[int, int], int] = {}
    exact = True
    for d in sorted(set(drones)):
        trucks = [v for v in range(data.n_trucks) if drones[v] == d]
        for p, stop in enumerate(data.stops):
            if budget is not None and budget.done():
                raise CandidatesUnfinished
            lo = float(min(data.from_start[v, p] for v in trucks))
            cs, ok = candidate_schedules(
                stop.flight_min,
                h,
                d,
                reward=stop.reward,
                reward_weight=w.reward,
                delay_weight=w.delivery_time,
                horizon=inst.reward_decay_horizon_min,
                arrive=(lo, arrive_hi),
                same_duration=same,
            )
            exact = exact and ok
            queues = data.default_schedule(trucks[0], p)[0]
            lpt = make_schedule(stop.flight_min, h, queues, data.job_weights(p))
            idx = next(
                (
                    i
                    for i, c in enumerate(cs)
                    if abs(c.duration - lpt.duration) < 1e-12
                    and np.allclose(c.offsets, lpt.offsets, rtol=0, atol=1e-12)
                ),
                None,
            )
            if idx is None:
                cs.append(lpt)
                idx = len(cs) - 1
            by_stop[(d, p)] = cs
            default[(d, p)] = idx
    return Candidates(by_stop, default, drones, exact, arrive_hi, route_hi)


def plan_score(data: PlanData, cands: Candidates, plan: Plan) -> tuple[float, bool]:
    """Float score and balance feasibility of a plan, timed as in the evaluator."""
    inst = data.instance
    w = inst.objective
    horizon = inst.reward_decay_horizon_min
    reward = delivery = flight = 0.0
    times = []
    for v, route in enumerate(plan.routes):
        t = 0.0
        prev = -1
        for p in route:
            t += float(data.from_start[v, p]) if prev < 0 else float(data.travel[prev, p])
            sched = cands.of(v, p)[plan.choice[(v, p)]]
            c = t + sched.offsets
            stop = data.stops[p]
            reward += float(np.sum(stop.reward * np.maximum(0.0, 1.0 - c / horizon)))
            delivery += float(np.sum(c))
            flight += float(np.sum(stop.flight_min))
            t += sched.duration
            prev = p
        t += float(data.start_end[v]) if prev < 0 else float(data.to_end[v, prev])
        times.append(t)
    tol = inst.balance_tolerance
    ok = is_balanced(max(times), min(times), tol)
    return weighted_score(w, reward, delivery, max(times), flight), ok


def plan_in(
    data: PlanData,
    cands: Candidates,
    routes: tuple[tuple[int, ...], ...],
    queues: dict[tuple[int, int], Queues],
) -> Plan:
    """A plan given by routes and queues, in ``cands``' indices (schedules matched by timing).

    A stop whose schedule is not among ``cands`` is left out of the choice (a partial hint).
    """
    choice = {}
    for (v, p), q in queues.items():
        dur, off = schedule_times(data.stops[p].flight_min, data.instance.drone.handling_min, q)
        for i, c in enumerate(cands.of(v, p)):
            if abs(c.duration - dur) < 1e-12 and np.allclose(c.offsets, off, rtol=0, atol=1e-12):
                choice[(v, p)] = i
    return Plan(routes, choice)


def greedy_plan(data: PlanData, cands: Candidates, solution: Solution) -> Plan | None:
    """The greedy's plan as routes and candidate indices (its LPT schedules are candidates)."""
    inst = data.instance
    routes: list[list[int]] = [[] for _ in inst.trucks]
    for r in solution.routes:
        routes[inst.truck_index[r.truck]] = [inst.parking_index[p] for p in r.stops]
    choice: dict[tuple[int, int], int] = {}
    for v, route in enumerate(routes):
        for p in route:
            idx = cands.default_index.get((int(data.drones[v]), p))
            if idx is None:
                return None
            choice[(v, p)] = idx
    return Plan(tuple(tuple(r) for r in routes), choice)
