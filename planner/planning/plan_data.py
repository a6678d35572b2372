"""Index-based planning data shared by the solvers, and conversion back to a Solution.

Solvers work on integer indices: trucks ``0..V-1``, parking points ``0..P-1``,
and at each stop its jobs ``0..n_p-1`` (the customers assigned to that parking
point, see :mod:`planner.model.assignment`). :class:`PlanData` holds the travel times and
each stop's jobs; :func:`build_solution` turns routes and schedules into a
:class:`~planner.model.solution.Solution` that the evaluator scores.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.evaluation.objective import is_balanced, weighted_score
from planner.model.assignment import assign_customers
from planner.model.instance import Instance
from planner.model.solution import Route, Solution, Sortie
from planner.planning.scheduling import (
    Queues,
    StopSchedule,
    lpt_schedule,
    pareto_schedules,
    schedule_times,
)

Routes = Sequence[Sequence[int]]


@dataclass(frozen=True)
class StopJobs:
    """The customers served from one parking point, with their shortest flights."""

    customers: tuple[int, ...]
    flight_min: np.ndarray
    reward: np.ndarray


@dataclass(frozen=True)
class PlanData:
    """Travel times and stop jobs of an instance, as arrays.

    Attributes
    ----------
    travel
        ``(P, P)`` truck minutes between parking points.
    from_start, to_end
        ``(V, P)`` truck minutes from each truck's start to each parking point and
        from each parking point to each truck's end.
    start_end
        ``(V,)`` minutes of a truck that drives straight from start to end.
    stops
        The jobs of each parking point.
    drones
        ``(V,)`` drones per truck.
    """

    instance: Instance
    travel: np.ndarray
    from_start: np.ndarray
    to_end: np.ndarray
    start_end: np.ndarray
    stops: tuple[StopJobs, ...]
    drones: np.ndarray
    _schedules: dict[tuple[int, int], tuple[Queues, float, np.ndarray]] = field(
        default_factory=dict, repr=False, compare=False
    )
    _pareto: dict[tuple[int, int], list[StopSchedule]] = field(
        default_factory=dict, repr=False, compare=False
    )

    @staticmethod
    def build(instance: Instance) -> PlanData:
        pp = np.array([p.xy for p in instance.parking_points], dtype=float).reshape(-1, 2)
        starts = np.array([t.start for t in instance.trucks], dtype=float)
        ends = np.array([t.end for t in instance.trucks], dtype=float)
        k = instance.truck_minutes_per_km
        travel = k * np.hypot(pp[:, None, 0] - pp[None, :, 0], pp[:, None, 1] - pp[None, :, 1])
        from_start = k * np.hypot(
            starts[:, None, 0] - pp[None, :, 0], starts[:, None, 1] - pp[None, :, 1]
        )
        to_end = k * np.hypot(ends[:, None, 0] - pp[None, :, 0], ends[:, None, 1] - pp[None, :, 1])
        start_end = k * np.hypot(*(starts - ends).T)
        stop_of = assign_customers(instance)
        members: list[list[int]] = [[] for _ in instance.parking_points]
        for ci, c in enumerate(instance.customers):
            pid = stop_of[c.id]
            if pid is not None:
                members[instance.parking_index[pid]].append(ci)
        stops = []
        for pi, cs in enumerate(members):
            pid = instance.parking_points[pi].id
            flights = np.array(
                [instance.shortest_flight_min(pid, instance.customers[c].id) for c in cs]
            )
            rewards = np.array([instance.customers[c].reward for c in cs])
            stops.append(StopJobs(tuple(cs), flights.reshape(-1), rewards.reshape(-1)))
        drones = np.array([t.drones for t in instance.trucks], dtype=int)
        return PlanData(instance, travel, from_start, to_end, start_end, tuple(stops), drones)

    @property
    def n_trucks(self) -> int:
        return len(self.instance.trucks)

    @property
    def n_parking(self) -> int:
        return len(self.instance.parking_points)

    def job_weights(self, p: int) -> np.ndarray:
        """Score lost per minute of delay of each job at stop ``p`` (before decay hits 0)."""
        w = self.instance.objective
        stop = self.stops[p]
        return w.reward * stop.reward / self.instance.reward_decay_horizon_min + w.delivery_time

    def default_schedule(self, truck: int, p: int) -> tuple[Queues, float, np.ndarray]:
        """LPT/WSPT schedule of stop ``p`` on ``truck``'s drones: queues, duration, offsets."""
        key = (int(self.drones[truck]), p)
        hit = self._schedules.get(key)
        if hit is None:
            stop = self.stops[p]
            h = self.instance.drone.handling_min
            queues = lpt_schedule(
                (stop.flight_min + h).tolist(), key[0], self.job_weights(p).tolist()
            )
            duration, offsets = schedule_times(stop.flight_min.tolist(), h, queues)
            hit = (queues, duration, offsets)
            self._schedules[key] = hit
        return hit

    def pareto_schedules(self, truck: int, p: int) -> list[StopSchedule]:
        """The (duration, weighted offsets) Pareto schedules of stop ``p`` on ``truck``.

        Exact for stops small enough to enumerate, else LPT variants, a shortest split and
        trade-offs (:func:`planner.planning.scheduling.pareto_schedules`). Computed once
        per (drone count, stop), on first use: the large stops' splits cost a few ms each.
        """
        key = (int(self.drones[truck]), p)
        hit = self._pareto.get(key)
        if hit is None:
            stop = self.stops[p]
            h = self.instance.drone.handling_min
            hit = pareto_schedules(stop.flight_min, h, key[0], self.job_weights(p))
            self._pareto[key] = hit
        return hit

    def route_time(self, truck: int, route: Sequence[int]) -> float:
        """Route time ``T_n`` of ``truck`` with default schedules at its stops."""
        if not route:
            return float(self.start_end[truck])
        t = float(self.from_start[truck, route[0]])
        for a, b in itertools.pairwise(route):
            t += self.default_schedule(truck, a)[1] + float(self.travel[a, b])
        return t + self.default_schedule(truck, route[-1])[1] + float(self.to_end[truck, route[-1]])


def build_solution(
    data: PlanData,
    routes: Routes,
    *,
    method: str,
    schedules: Mapping[tuple[int, int], Queues] | None = None,
    extra: Mapping[str, Any] | None = None,
) -> Solution:
    """A :class:`Solution` from index routes and (optional) stop schedules.

    ``schedules[(truck, p)]`` overrides the default LPT schedule of stop ``p``.
    Sorties fly the shortest path, so ``flight_min`` is left out (spec section 3).
    """
    inst = data.instance
    out_routes = []
    sorties = []
    for v, route in enumerate(routes):
        truck = inst.trucks[v]
        out_routes.append(Route(truck.id, tuple(inst.parking_points[p].id for p in route)))
        for p in route:
            queues = (schedules or {}).get((v, p)) or data.default_schedule(v, p)[0]
            jobs = data.stops[p].customers
            for d, queue in enumerate(queues):
                for k in queue:
                    sorties.append(
                        Sortie(truck.id, d, inst.parking_points[p].id, inst.customers[jobs[k]].id)
                    )
    return Solution(inst.name, method, tuple(out_routes), tuple(sorties), dict(extra or {}))


def plan_objective(data: PlanData, routes: Routes) -> tuple[float, bool]:
    """Score and balance feasibility of index routes with default schedules.

    The same arithmetic as :func:`planner.evaluation.evaluator.evaluate` on the plan that
    :func:`build_solution` makes from ``routes``, without building it: solvers use it
    to compare candidates, and the evaluator re-scores the one they return.
    """
    inst = data.instance
    w = inst.objective
    horizon = inst.reward_decay_horizon_min
    reward = 0.0
    delivery = 0.0
    flight = 0.0
    times = []
    for v, route in enumerate(routes):
        t = 0.0
        prev = -1
        for p in route:
            t += float(data.from_start[v, p]) if prev < 0 else float(data.travel[prev, p])
            _, duration, offsets = data.default_schedule(v, p)
            c = t + offsets
            stop = data.stops[p]
            reward += float(np.sum(stop.reward * np.maximum(0.0, 1.0 - c / horizon)))
            delivery += float(np.sum(c))
            flight += float(np.sum(stop.flight_min))
            t += duration
            prev = p
        t += float(data.start_end[v]) if prev < 0 else float(data.to_end[v, prev])
        times.append(t)
    makespan = max(times)
    tol = inst.balance_tolerance
    balanced = is_balanced(makespan, min(times), tol)
    score = weighted_score(w, reward, delivery, makespan, flight)
    return score, balanced


def plan_data(instance: Instance) -> PlanData:
    """The instance's :class:`PlanData`, built on first use and kept with the instance."""
    return instance.derived("plan_data", PlanData.build)
