"""Feasibility rules of a plan (spec sections 3 and 6), reported as violations.

:func:`planner.evaluation.evaluator.evaluate` calls these while it times the plan; each broken rule
becomes one :class:`Violation` with a code and the ids involved, so that an infeasible
plan is still scored and every problem is named.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

from planner.model.geometry import point_polyline_distance, polyline_length
from planner.model.instance import Instance
from planner.model.solution import Solution, Sortie
from planner.model.tolerances import PATH_POINT_TOLERANCE_KM, TIME_TOLERANCE_MIN


@dataclass(frozen=True)
class Violation:
    """One broken feasibility rule: a code, the ids involved and a readable message."""

    code: str
    ids: tuple[str, ...]
    message: str

    def to_json(self) -> list[str]:
        return [self.code, *self.ids]


class ViolationLog:
    """Collects violations, one per (code, ids)."""

    def __init__(self) -> None:
        self.items: dict[tuple[str, tuple[str, ...]], Violation] = {}

    def add(self, code: str, ids: tuple[str, ...], message: str) -> None:
        self.items.setdefault((code, ids), Violation(code, ids, message))


def sortie_flight(instance: Instance, s: Sortie) -> float:
    """The sortie's stated ``flight_min``, else the shortest (NaN for unknown ids)."""
    if s.flight_min is not None:
        return s.flight_min
    if s.parking_point in instance.parking_index and s.customer in instance.customer_index:
        return instance.shortest_flight_min(s.parking_point, s.customer)
    return math.nan


def check_routes(
    instance: Instance, solution: Solution, chk: ViolationLog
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


def check_sorties(
    instance: Instance,
    solution: Solution,
    routes: dict[str, tuple[str, ...]],
    flights: list[float],
    chk: ViolationLog,
) -> None:
    """Rules 1 and 3–6: each sortie on its own, then how often each customer is served."""
    count: dict[str, int] = defaultdict(int)
    for s, flight in zip(solution.sorties, flights, strict=True):
        count[s.customer] += 1
        if _known_ids(instance, s, chk):
            _check_sortie(instance, s, flight, routes, chk)
    for cid, n in count.items():
        if n > 1 and cid in instance.customer_index:
            chk.add("served_twice", (cid,), f"customer {cid!r} is served by {n} sorties")
    for c in instance.customers:
        if count[c.id] == 0:
            chk.add("not_served", (c.id,), f"customer {c.id!r} is not served")


def _known_ids(instance: Instance, s: Sortie, chk: ViolationLog) -> bool:
    """Whether the sortie's customer, truck and parking point exist (the first unknown one
    is reported; the sortie's other rules are then not checked)."""
    if s.customer not in instance.customer_index:
        chk.add("unknown_customer", (s.customer,), f"sortie to unknown customer {s.customer!r}")
        return False
    if s.truck not in instance.truck_index:
        chk.add(
            "unknown_truck",
            (s.truck,),
            f"sortie to {s.customer!r} from unknown truck {s.truck!r}",
        )
        return False
    if s.parking_point not in instance.parking_index:
        chk.add(
            "unknown_parking_point",
            (s.parking_point,),
            f"sortie to {s.customer!r} from unknown parking point",
        )
        return False
    return True


def _check_sortie(
    instance: Instance,
    s: Sortie,
    flight: float,
    routes: dict[str, tuple[str, ...]],
    chk: ViolationLog,
) -> None:
    """Where a sortie leaves from, which drone flies it, and how long it flies."""
    if s.parking_point not in routes.get(s.truck, ()):
        chk.add(
            "sortie_off_route",
            (s.customer, s.truck, s.parking_point),
            f"sortie to {s.customer!r} leaves from {s.parking_point!r}, not a stop of {s.truck!r}",
        )
    drones = instance.trucks[instance.truck_index[s.truck]].drones
    if not 0 <= s.drone < drones:
        chk.add(
            "bad_drone", (s.customer, s.truck), f"drone {s.drone} of {s.truck!r} (it has {drones})"
        )
    customer = instance.customers[instance.customer_index[s.customer]]
    if customer.parking_point is not None and customer.parking_point != s.parking_point:
        chk.add(
            "wrong_parking_point",
            (s.customer, s.parking_point),
            f"{s.customer!r} must be served from {customer.parking_point!r}, "
            f"not {s.parking_point!r}",
        )
    _check_flight(instance, s, flight, chk)


def _check_flight(instance: Instance, s: Sortie, flight: float, chk: ViolationLog) -> None:
    """Not faster than the shortest flight, within the endurance, and a valid stated path."""
    eps = TIME_TOLERANCE_MIN
    # A sortie without flight_min already flies the shortest time (sortie_flight).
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
