"""The evaluator: the one place where plans are timed and scored (spec sections 4–6).

Every solver's result is re-scored here, and tests check that a solver's claimed
score equals :func:`evaluate`'s. An infeasible plan is still timed and scored, with
each broken rule reported as a :class:`Violation`.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from planner.evaluation.feasibility import (
    Violation,
    ViolationLog,
    check_routes,
    check_sorties,
    path_problem,
    sortie_flight,
)
from planner.evaluation.objective import is_balanced, weighted_score
from planner.model.instance import Instance, Point
from planner.model.solution import Solution

__all__ = [
    "Deliveries",
    "Evaluation",
    "SortieTiming",
    "StopVisit",
    "Timeline",
    "Violation",
    "account_deliveries",
    "evaluate",
    "path_problem",
    "replay_timeline",
]


@dataclass(frozen=True)
class StopVisit:
    """A truck parked at a stop from ``arrive_min`` to ``depart_min``."""

    truck: str
    parking_point: str
    arrive_min: float
    depart_min: float


@dataclass(frozen=True)
class SortieTiming:
    """When sortie number ``index`` (position in ``solution.sorties``) ran."""

    index: int
    start_min: float
    delivery_min: float
    end_min: float
    flight_min: float


@dataclass(frozen=True)
class Evaluation:
    """Everything the spec's section 5 asks an evaluator to report, and the timeline.

    ``to_dict`` gives the spec's metric names as keys.
    """

    feasible: bool
    violations: tuple[Violation, ...]
    score: float
    total_reward: float
    mean_delivery_min: float
    max_delivery_min: float
    makespan_min: float
    route_min: dict[str, float]
    balance_ratio: float
    total_flight_min: float
    total_delivery_min: float
    truck_travel_min: float
    truck_wait_min: float
    served: int
    delivery_min: dict[str, float] = field(default_factory=dict)
    stops: tuple[StopVisit, ...] = ()
    sortie_times: tuple[SortieTiming, ...] = ()

    def to_dict(self, *, timeline: bool = False) -> dict[str, Any]:
        """JSON-ready metrics; non-finite numbers become null."""
        out: dict[str, Any] = {
            "feasible": self.feasible,
            "violations": [v.to_json() for v in self.violations],
            "score": _finite(self.score),
            "total_reward": _finite(self.total_reward),
            "mean_delivery_min": _finite(self.mean_delivery_min),
            "max_delivery_min": _finite(self.max_delivery_min),
            "makespan_min": _finite(self.makespan_min),
            "route_min": {k: _finite(v) for k, v in self.route_min.items()},
            "balance_ratio": _finite(self.balance_ratio),
            "total_flight_min": _finite(self.total_flight_min),
            "total_delivery_min": _finite(self.total_delivery_min),
            "truck_travel_min": _finite(self.truck_travel_min),
            "truck_wait_min": _finite(self.truck_wait_min),
            "served": self.served,
        }
        if timeline:
            out["delivery_min"] = dict(self.delivery_min)
            out["stops"] = [
                {
                    "truck": s.truck,
                    "parking_point": s.parking_point,
                    "arrive_min": s.arrive_min,
                    "depart_min": s.depart_min,
                }
                for s in self.stops
            ]
        return out


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def evaluate(instance: Instance, solution: Solution) -> Evaluation:
    """Time and score ``solution`` on ``instance`` exactly as the spec defines.

    Parameters
    ----------
    instance
        A validated instance.
    solution
        Any plan in the spec's shape; unknown ids and broken rules become violations.

    Returns
    -------
    Evaluation
        Metrics, violations and the timeline (stop visits, sortie times).
    """
    chk = ViolationLog()
    routes = check_routes(instance, solution, chk)
    flights = [sortie_flight(instance, s) for s in solution.sorties]
    check_sorties(instance, solution, routes, flights, chk)
    timeline = replay_timeline(instance, solution, routes, flights)
    deliveries = account_deliveries(instance, solution, timeline.sortie_times)
    # fsum: exactly rounded, so the total does not depend on the order of the sorties.
    total_flight = math.fsum(f for f in flights if not math.isnan(f))
    makespan = max(timeline.route_min.values())
    shortest = min(timeline.route_min.values())
    _check_balance(instance, timeline.route_min, makespan, shortest, chk)
    score = weighted_score(
        instance.objective, deliveries.reward, deliveries.total_min, makespan, total_flight
    )
    violations = tuple(chk.items.values())
    delivered = deliveries.times
    return Evaluation(
        feasible=not violations,
        violations=violations,
        score=score,
        total_reward=deliveries.reward,
        mean_delivery_min=deliveries.total_min / len(delivered) if delivered else 0.0,
        max_delivery_min=max(delivered, default=0.0),
        makespan_min=makespan,
        route_min=timeline.route_min,
        balance_ratio=_balance_ratio(makespan, shortest),
        total_flight_min=total_flight,
        total_delivery_min=deliveries.total_min,
        truck_travel_min=timeline.travel_min,
        truck_wait_min=timeline.wait_min,
        served=len(deliveries.first_min),
        delivery_min=deliveries.first_min,
        stops=timeline.stops,
        sortie_times=timeline.sortie_times,
    )


# -- the timeline (spec section 4) -----------------------------------------------------------
@dataclass(frozen=True)
class Timeline:
    """The replayed plan: each truck's route time, its stop visits and the sortie times.

    ``travel_min`` and ``wait_min`` sum the trucks' driving and parked-waiting minutes.
    """

    route_min: dict[str, float]
    stops: tuple[StopVisit, ...]
    sortie_times: tuple[SortieTiming, ...]
    travel_min: float
    wait_min: float


def replay_timeline(
    instance: Instance,
    solution: Solution,
    routes: dict[str, tuple[str, ...]],
    flights: list[float],
) -> Timeline:
    """Drive every truck's route, running the drone queues at each stop (spec section 4).

    Unknown parking points are skipped; a repeated stop (already a violation) launches
    nothing. A truck leaves a stop when it and all its drones are done.
    """
    queues = _sortie_queues(solution)
    route_min: dict[str, float] = {}
    stops: list[StopVisit] = []
    timings: list[SortieTiming] = []
    travel_total = 0.0
    wait_total = 0.0
    for truck in instance.trucks:
        t = 0.0
        here: Point = truck.start
        seen: set[str] = set()
        for pid in routes.get(truck.id, ()):
            if pid not in instance.parking_index:
                continue
            p = instance.parking_points[instance.parking_index[pid]]
            leg = instance.truck_minutes(here, p.xy)
            travel_total += leg
            arrive = t + leg
            queue = () if pid in seen else queues.get((truck.id, pid), ())
            depart = _run_drones(instance, solution, queue, flights, arrive, timings)
            seen.add(pid)
            wait_total += depart - arrive
            stops.append(StopVisit(truck.id, pid, arrive, depart))
            t = depart
            here = p.xy
        leg = instance.truck_minutes(here, truck.end)
        travel_total += leg
        route_min[truck.id] = t + leg
    return Timeline(route_min, tuple(stops), tuple(timings), travel_total, wait_total)


def _sortie_queues(solution: Solution) -> dict[tuple[str, str], list[int]]:
    """Sortie indices per (truck, parking point), in list order (spec section 4, step 2)."""
    queues: dict[tuple[str, str], list[int]] = defaultdict(list)
    for i, s in enumerate(solution.sorties):
        queues[(s.truck, s.parking_point)].append(i)
    return queues


def _run_drones(
    instance: Instance,
    solution: Solution,
    queue: Sequence[int],
    flights: list[float],
    arrive: float,
    timings: list[SortieTiming],
) -> float:
    """Each drone runs its own queue from the truck's arrival; returns the departure.

    Appends one :class:`SortieTiming` per sortie of ``queue`` to ``timings``.
    """
    h = instance.drone.handling_min
    clocks: dict[int, float] = {}
    for i in queue:
        s = solution.sorties[i]
        start = clocks.get(s.drone, arrive)
        # A sortie to an unknown customer with no stated flight has no flight time; it is
        # already a violation, and timing it as handling only keeps every later time (and
        # the score of the broken plan) finite instead of NaN.
        flight = 0.0 if math.isnan(flights[i]) else flights[i]
        delivered_at = start + h + flight / 2.0
        end = start + h + flight
        clocks[s.drone] = end
        timings.append(SortieTiming(i, start, delivered_at, end, flights[i]))
    return max([arrive, *clocks.values()])


# -- rewards, deliveries and the balance (spec section 5) ------------------------------------
@dataclass(frozen=True)
class Deliveries:
    """Each known customer's first delivery time, and the decayed reward they earn.

    ``times`` lists the delivery times in instance order; ``total_min`` is their sum.
    """

    first_min: dict[str, float]
    reward: float
    total_min: float
    times: tuple[float, ...]


def account_deliveries(
    instance: Instance, solution: Solution, timings: Sequence[SortieTiming]
) -> Deliveries:
    """The first delivery of each customer and ``sum reward * max(0, 1 - C / horizon)``."""
    first: dict[str, float] = {}
    for timing in timings:
        cid = solution.sorties[timing.index].customer
        if cid in instance.customer_index and cid not in first:
            first[cid] = timing.delivery_min
    horizon = instance.reward_decay_horizon_min
    reward = 0.0
    total = 0.0
    times = []
    for c in instance.customers:
        if c.id in first:
            ck = first[c.id]
            reward += c.reward * max(0.0, 1.0 - ck / horizon)
            total += ck
            times.append(ck)
    return Deliveries(first, reward, total, tuple(times))


def _check_balance(
    instance: Instance,
    route_min: dict[str, float],
    makespan: float,
    shortest: float,
    chk: ViolationLog,
) -> None:
    """Rule 7: the longest route within ``(1 + balance_tolerance)`` of the shortest."""
    tol = instance.balance_tolerance
    if is_balanced(makespan, shortest, tol):
        return
    longest = max(route_min, key=lambda k: route_min[k])
    fastest = min(route_min, key=lambda k: route_min[k])
    chk.add(
        "balance",
        (longest, fastest),
        f"route time {makespan:.6g} of {longest} exceeds "
        f"(1 + {tol:g}) x {shortest:.6g} of {fastest}",
    )


def _balance_ratio(makespan: float, shortest: float) -> float:
    """Longest over shortest route time (1 when all are 0, inf when only the shortest is)."""
    return makespan / shortest if shortest > 0 else 1.0 if makespan == 0 else math.inf
