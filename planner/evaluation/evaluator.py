"""The evaluator: the one place where plans are timed and scored (spec sections 4–6).

Every solver's result is re-scored here, and tests check that a solver's claimed
score equals :func:`evaluate`'s. An infeasible plan is still timed and scored, with
each broken rule reported as a :class:`Violation`.
"""

from __future__ import annotations

import math
from collections import defaultdict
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
    "Evaluation",
    "SortieTiming",
    "StopVisit",
    "Violation",
    "evaluate",
    "path_problem",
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

    # Sorties grouped per (truck, parking point), in list order: each drone runs its own
    # queue from the truck's arrival (spec section 4, step 2).
    queue: dict[tuple[str, str], list[int]] = defaultdict(list)
    for i, s in enumerate(solution.sorties):
        queue[(s.truck, s.parking_point)].append(i)

    h = instance.drone.handling_min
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
            clocks: dict[int, float] = {}
            if pid not in seen:  # a repeated stop (already a violation) launches nothing
                for i in queue.get((truck.id, pid), ()):
                    s = solution.sorties[i]
                    start = clocks.get(s.drone, arrive)
                    delivered_at = start + h + flights[i] / 2.0
                    end = start + h + flights[i]
                    clocks[s.drone] = end
                    timings.append(SortieTiming(i, start, delivered_at, end, flights[i]))
            seen.add(pid)
            depart = max([arrive, *clocks.values()])
            wait_total += depart - arrive
            stops.append(StopVisit(truck.id, pid, arrive, depart))
            t = depart
            here = p.xy
        leg = instance.truck_minutes(here, truck.end)
        travel_total += leg
        route_min[truck.id] = t + leg

    delivery: dict[str, float] = {}
    for timing in timings:
        cid = solution.sorties[timing.index].customer
        if cid in instance.customer_index and cid not in delivery:
            delivery[cid] = timing.delivery_min

    horizon = instance.reward_decay_horizon_min
    reward = 0.0
    total_delivery = 0.0
    delivered = []
    for c in instance.customers:
        if c.id in delivery:
            ck = delivery[c.id]
            reward += c.reward * max(0.0, 1.0 - ck / horizon)
            total_delivery += ck
            delivered.append(ck)
    # fsum: exactly rounded, so the total does not depend on the order of the sorties.
    total_flight = math.fsum(f for f in flights if not math.isnan(f))
    makespan = max(route_min.values())
    shortest = min(route_min.values())
    ratio = makespan / shortest if shortest > 0 else 1.0 if makespan == 0 else math.inf

    tol = instance.balance_tolerance
    if not is_balanced(makespan, shortest, tol):
        longest = max(route_min, key=lambda k: route_min[k])
        fastest = min(route_min, key=lambda k: route_min[k])
        chk.add(
            "balance",
            (longest, fastest),
            f"route time {makespan:.6g} of {longest} exceeds "
            f"(1 + {tol:g}) x {shortest:.6g} of {fastest}",
        )

    score = weighted_score(instance.objective, reward, total_delivery, makespan, total_flight)
    violations = tuple(chk.items.values())
    return Evaluation(
        feasible=not violations,
        violations=violations,
        score=score,
        total_reward=reward,
        mean_delivery_min=total_delivery / len(delivered) if delivered else 0.0,
        max_delivery_min=max(delivered, default=0.0),
        makespan_min=makespan,
        route_min=route_min,
        balance_ratio=ratio,
        total_flight_min=total_flight,
        total_delivery_min=total_delivery,
        truck_travel_min=travel_total,
        truck_wait_min=wait_total,
        served=len(delivery),
        delivery_min=delivery,
        stops=tuple(stops),
        sortie_times=tuple(timings),
    )
