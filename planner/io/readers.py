"""Strict readers of decoded JSON: the spec's instance and solution objects, typed.

Unknown fields, wrong types and non-finite numbers raise :class:`InputError` naming the
field and the id (spec sections 2 and 3); missing optional fields get the spec's defaults.
What the values must satisfy is the :class:`Instance`'s own business
(:mod:`planner.model.invariants`). :mod:`planner.io.json_io` adds the file name and the
reachability check.
"""

from __future__ import annotations

from typing import Any

from planner.io.fields import FieldReader, item_id, kind, number, point
from planner.model.errors import InputError
from planner.model.instance import (
    SCHEMA_VERSION,
    Customer,
    DroneSpec,
    Instance,
    Objective,
    Obstacle,
    ParkingPoint,
    Truck,
)
from planner.model.solution import Route, Solution, Sortie

_INSTANCE_FIELDS = {
    "schema_version",
    "name",
    "trucks",
    "truck_speed_kmh",
    "road_factor",
    "drone",
    "parking_points",
    "customers",
    "obstacles",
    "reward_decay",
    "balance_tolerance",
    "objective",
}
_SOLUTION_FIELDS = {"schema_version", "instance", "method", "routes", "sorties"}
_SORTIE_FIELDS = {"truck", "drone", "parking_point", "customer", "flight_min", "path"}


def read_instance(data: Any) -> Instance:
    """The :class:`Instance` of decoded JSON; its constructor checks the invariants.

    Parts are read in file order, so the first error found is the first in the file.
    """
    top = FieldReader(data, "")
    top.only(_INSTANCE_FIELDS)
    version = top.integer("schema_version")
    if version != SCHEMA_VERSION:
        raise InputError(
            f"unsupported schema version {version} (expected 1)", field="schema_version"
        )
    name = top.string("name")
    trucks = _read_trucks(top)
    drone = _read_drone(top)
    parking = _read_parking_points(top)
    customers = _read_customers(top)
    obstacles = _read_obstacles(top)
    horizon = _read_horizon(top)
    tolerance = _read_balance_tolerance(top)
    objective = _read_objective(top)
    return Instance(
        name=name,
        trucks=trucks,
        parking_points=parking,
        customers=customers,
        obstacles=obstacles,
        truck_speed_kmh=top.number("truck_speed_kmh", 40.0),
        road_factor=top.number("road_factor", 1.0),
        drone=drone,
        reward_decay_horizon_min=horizon,
        balance_tolerance=tolerance,
        objective=objective,
    )


def _read_trucks(top: FieldReader) -> tuple[Truck, ...]:
    trucks = []
    for i, item in enumerate(top.items("trucks")):
        where = f"trucks[{i}]"
        tid = item_id(item, where)
        r = FieldReader(item, where, tid)
        r.only({"id", "start", "end", "drones"})
        trucks.append(Truck(tid, r.point("start"), r.point("end"), r.integer("drones")))
    return tuple(trucks)


def _read_drone(top: FieldReader) -> DroneSpec:
    drone = DroneSpec()
    if not top.has("drone"):
        return drone
    r = FieldReader(top.raw("drone"), "drone")
    r.only({"speed_kmh", "max_flight_min", "handling_min"})
    return DroneSpec(
        speed_kmh=r.number("speed_kmh", drone.speed_kmh),
        max_flight_min=r.number("max_flight_min", drone.max_flight_min),
        handling_min=r.number("handling_min", drone.handling_min),
    )


def _read_parking_points(top: FieldReader) -> tuple[ParkingPoint, ...]:
    parking = []
    for i, item in enumerate(top.items("parking_points")):
        where = f"parking_points[{i}]"
        pid = item_id(item, where)
        r = FieldReader(item, where, pid)
        r.only({"id", "x", "y"})
        parking.append(ParkingPoint(pid, r.number("x"), r.number("y")))
    return tuple(parking)


def _read_customers(top: FieldReader) -> tuple[Customer, ...]:
    customers = []
    for i, item in enumerate(top.items("customers", default_empty=True)):
        where = f"customers[{i}]"
        cid = item_id(item, where)
        r = FieldReader(item, where, cid)
        r.only({"id", "x", "y", "reward", "parking_point"})
        pp = (
            r.string("parking_point")
            if r.has("parking_point") and r.raw("parking_point") is not None
            else None
        )
        customers.append(Customer(cid, r.number("x"), r.number("y"), r.number("reward", 10.0), pp))
    return tuple(customers)


def _read_obstacles(top: FieldReader) -> tuple[Obstacle, ...]:
    obstacles = []
    for i, item in enumerate(top.items("obstacles", default_empty=True)):
        where = f"obstacles[{i}]"
        oid = item_id(item, where)
        r = FieldReader(item, where, oid)
        r.only({"id", "polygon"})
        poly = r.items("polygon")
        pts = tuple(point(v, f"{where}.polygon[{j}]", oid) for j, v in enumerate(poly))
        obstacles.append(Obstacle(oid, pts))
    return tuple(obstacles)


def _read_horizon(top: FieldReader) -> float:
    if not top.has("reward_decay"):
        return 480.0
    r = FieldReader(top.raw("reward_decay"), "reward_decay")
    r.only({"horizon_min"})
    return r.number("horizon_min", 480.0)


def _read_balance_tolerance(top: FieldReader) -> float | None:
    if not top.has("balance_tolerance"):
        return 0.3
    raw = top.raw("balance_tolerance")
    return None if raw is None else number(raw, "balance_tolerance", None)


def _read_objective(top: FieldReader) -> Objective:
    objective = Objective()
    if not top.has("objective"):
        return objective
    r = FieldReader(top.raw("objective"), "objective")
    r.only({"reward", "delivery_time", "makespan", "flight_time"})
    return Objective(
        reward=r.number("reward", objective.reward),
        delivery_time=r.number("delivery_time", objective.delivery_time),
        makespan=r.number("makespan", objective.makespan),
        flight_time=r.number("flight_time", objective.flight_time),
    )


# -- solutions -------------------------------------------------------------------------------
def read_solution(data: Any) -> Solution:
    """The :class:`Solution` of decoded JSON: shapes and types only."""
    top = FieldReader(data, "")
    version = top.integer("schema_version") if top.has("schema_version") else SCHEMA_VERSION
    if version != SCHEMA_VERSION:
        raise InputError(
            f"unsupported schema version {version} (expected 1)", field="schema_version"
        )
    routes = _read_routes(top)
    sorties = tuple(
        _read_sortie(item, f"sorties[{i}]") for i, item in enumerate(top.items("sorties"))
    )
    return Solution(
        instance=top.string("instance"),
        method=top.string("method") if top.has("method") else "unknown",
        routes=routes,
        sorties=sorties,
        extra={k: v for k, v in data.items() if k not in _SOLUTION_FIELDS},
    )


def _read_routes(top: FieldReader) -> tuple[Route, ...]:
    routes = []
    for i, item in enumerate(top.items("routes")):
        r = FieldReader(item, f"routes[{i}]")
        truck = r.string("truck")
        r = FieldReader(item, f"routes[{i}]", truck)
        stops = r.items("stops")
        for j, s in enumerate(stops):
            if not isinstance(s, str):
                raise InputError(
                    f"must be a parking point id, got {kind(s)}",
                    field=f"routes[{i}].stops[{j}]",
                    id=truck,
                )
        routes.append(Route(truck, tuple(stops)))
    return tuple(routes)


def _read_sortie(item: Any, where: str) -> Sortie:
    """One sortie; fields outside the spec are kept in ``extra``."""
    r = FieldReader(item, where)
    customer = r.string("customer")
    r = FieldReader(item, where, customer)
    flight = (
        r.number("flight_min", minimum=0.0)
        if r.has("flight_min") and r.raw("flight_min") is not None
        else None
    )
    path = None
    if r.has("path") and r.raw("path") is not None:
        path = tuple(
            point(v, f"{where}.path[{j}]", customer) for j, v in enumerate(r.items("path"))
        )
    return Sortie(
        truck=r.string("truck"),
        drone=r.integer("drone"),
        parking_point=r.string("parking_point"),
        customer=customer,
        flight_min=flight,
        path=path,
        extra={k: v for k, v in item.items() if k not in _SORTIE_FIELDS},
    )
