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

from planner.geometry import point_polyline_distance, polyline_length
from planner.instance import Instance, Point
from planner.solution import Solution, Sortie

#: Absolute tolerance (minutes) of the flight-time and balance rules (spec section 6).
TIME_TOLERANCE_MIN = 1e-6
#: A stated path must start, end and pass within this distance (km) of its points.
PATH_POINT_TOLERANCE_KM = 1e-3


@dataclass(frozen=True)
class Violation:
    """One broken feasibility rule: a code, the ids involved and a readable message."""

    code: str
    ids: tuple[str, ...]
    message: str

    def to_json(self) -> list[str]:
        return [self.code, *self.ids]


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


class _Checker:
    """Collects violations, one per (code, ids)."""

    def __init__(self) -> None:
        self.items: dict[tuple[str, tuple[str, ...]], Violation] = {}

    def add(self, code: str, ids: tuple[str, ...], message: str) -> None:
        self.items.setdefault((code, ids), Violation(code, ids, message))


def _sortie_flight(instance: Instance, s: Sortie) -> float:
    if s.flight_min is not None:
        return s.flight_min
    if s.parking_point in instance.parking_index and s.customer in instance.customer_index:
        return instance.shortest_flight_min(s.parking_point, s.customer)
    return math.nan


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
    chk = _Checker()
    routes = _check_routes(instance, solution, chk)
    flights = [_sortie_flight(instance, s) for s in solution.sorties]
    _check_sorties(instance, solution, routes, flights, chk)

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
    if tol is not None and makespan > (1.0 + tol) * shortest + TIME_TOLERANCE_MIN:
        longest = max(route_min, key=lambda k: route_min[k])
        fastest = min(route_min, key=lambda k: route_min[k])
        chk.add(
            "balance",
            (longest, fastest),
            f"route time {makespan:.6g} of {longest} exceeds "
            f"(1 + {tol:g}) x {shortest:.6g} of {fastest}",
        )

    w = instance.objective
    score = (
        w.reward * reward
        - w.delivery_time * total_delivery
        - w.makespan * makespan
        - w.flight_time * total_flight
    )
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


def _check_routes(
    instance: Instance, solution: Solution, chk: _Checker
) -> dict[str, tuple[str, ...]]:
    """Rule 2; returns the (first) route of each known truck."""
    routes: dict[str, tuple[str, ...]] = {}
    for r in solution.routes:
        if r.truck not in instance.truck_index:
            chk.add("unknown_truck", (r.truck,), f"route of unknown truck {r.truck!r}")
        elif r.truck in routes:
            chk.add("duplicate_route", (r.truck,), f"truck {r.truck!r} has more than one route")
        else:
            routes[r.truck] = r.stops
    for t in instance.trucks:
        if t.id not in routes:
            chk.add("missing_route", (t.id,), f"truck {t.id!r} has no route")
    visits: dict[str, int] = defaultdict(int)
    for tid, stops in routes.items():
        for pid in stops:
            if pid not in instance.parking_index:
                chk.add(
                    "unknown_parking_point",
                    (pid,),
                    f"route of {tid!r} visits unknown parking point {pid!r}",
                )
            visits[pid] += 1
    for p in instance.parking_points:
        if visits[p.id] == 0:
            chk.add(
                "parking_point_not_visited",
                (p.id,),
                f"parking point {p.id!r} is not a stop of any truck",
            )
        elif visits[p.id] > 1:
            chk.add(
                "parking_point_visited_twice",
                (p.id,),
                f"parking point {p.id!r} is a stop {visits[p.id]} times",
            )
    return routes


def _check_sorties(
    instance: Instance,
    solution: Solution,
    routes: dict[str, tuple[str, ...]],
    flights: list[float],
    chk: _Checker,
) -> None:
    """Rules 1 and 3–6."""
    count: dict[str, int] = defaultdict(int)
    eps = TIME_TOLERANCE_MIN
    for s, flight in zip(solution.sorties, flights, strict=True):
        count[s.customer] += 1
        if s.customer not in instance.customer_index:
            chk.add("unknown_customer", (s.customer,), f"sortie to unknown customer {s.customer!r}")
            continue
        customer = instance.customers[instance.customer_index[s.customer]]
        if s.truck not in instance.truck_index:
            chk.add(
                "unknown_truck",
                (s.truck,),
                f"sortie to {s.customer!r} from unknown truck {s.truck!r}",
            )
            continue
        if s.parking_point not in instance.parking_index:
            chk.add(
                "unknown_parking_point",
                (s.parking_point,),
                f"sortie to {s.customer!r} from unknown parking point",
            )
            continue
        if s.parking_point not in routes.get(s.truck, ()):
            chk.add(
                "sortie_off_route",
                (s.customer, s.truck, s.parking_point),
                f"sortie to {s.customer!r} leaves from {s.parking_point!r}, "
                f"not a stop of {s.truck!r}",
            )
        drones = instance.trucks[instance.truck_index[s.truck]].drones
        if not 0 <= s.drone < drones:
            chk.add(
                "bad_drone",
                (s.customer, s.truck),
                f"drone {s.drone} of {s.truck!r} (it has {drones})",
            )
        if customer.parking_point is not None and customer.parking_point != s.parking_point:
            chk.add(
                "wrong_parking_point",
                (s.customer, s.parking_point),
                f"{s.customer!r} must be served from {customer.parking_point!r}, "
                f"not {s.parking_point!r}",
            )
        # A sortie without flight_min already flies the shortest time (_sortie_flight).
        shortest = (
            flight
            if s.flight_min is None
            else instance.shortest_flight_min(s.parking_point, s.customer)
        )
        if not flight >= shortest - eps:
            chk.add(
                "too_fast",
                (s.customer,),
                f"flight {flight:.6g} min is shorter than the shortest {shortest:.6g}",
            )
        if not flight <= instance.drone.max_flight_min + eps:
            chk.add(
                "endurance",
                (s.customer,),
                f"flight {flight:.6g} min exceeds max_flight_min {instance.drone.max_flight_min:g}",
            )
        if s.path is not None:
            problem = path_problem(instance, s, flight)
            if problem:
                chk.add("bad_path", (s.customer,), problem)
    for cid, n in count.items():
        if n > 1 and cid in instance.customer_index:
            chk.add("served_twice", (cid,), f"customer {cid!r} is served by {n} sorties")
    for c in instance.customers:
        if count[c.id] == 0:
            chk.add("not_served", (c.id,), f"customer {c.id!r} is not served")


def path_problem(instance: Instance, s: Sortie, flight: float) -> str:
    """Why a stated path breaks spec section 3, or '' when it is fine."""
    assert s.path is not None
    p = instance.parking_points[instance.parking_index[s.parking_point]]
    c = instance.customers[instance.customer_index[s.customer]]
    path = s.path
    tol = PATH_POINT_TOLERANCE_KM
    if len(path) < 2:
        return "path has fewer than two points"
    if math.dist(path[0], p.xy) > tol or math.dist(path[-1], p.xy) > tol:
        return f"path does not start and end at {s.parking_point!r}"
    if point_polyline_distance(c.xy, path) > tol:
        return f"path does not pass the customer {s.customer!r}"
    hit = instance.geometry.path_incursion(path)
    if hit is not None:
        return f"path enters obstacle {instance.obstacles[hit].id!r}"
    needed = polyline_length(path) / instance.drone.speed_kmh * 60.0
    if needed > flight + TIME_TOLERANCE_MIN:
        return f"path needs {needed:.6g} min, more than its flight_min {flight:.6g}"
    return ""
