"""JSON reading and writing of instances and solutions, with defaults and type checks.

Reading is strict: unknown fields, wrong types and non-finite numbers are errors
that name the file, the field and the id (spec section 2). The instance's own rules
(numbers in range, unique ids, references, polygons) are checked when the
:class:`Instance` is constructed (:mod:`planner.model.invariants`), and reachability by
:func:`planner.model.validation.check_reachable`; errors from both name the file too.
Writing is atomic (:mod:`planner.io.files`).
"""

from __future__ import annotations

import os
from typing import Any

from planner.io.fields import FieldReader, item_id, kind, number, point
from planner.io.files import read_json, write_json_atomic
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
from planner.model.validation import check_reachable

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


def parse_instance(data: Any, *, source: str = "", require_reachable: bool = True) -> Instance:
    """Build a validated :class:`Instance` from decoded JSON.

    Parameters
    ----------
    data
        The decoded JSON object.
    source
        The file name used in error messages.
    require_reachable
        Check that every customer can be served within drone endurance. Off only for
        tools that create parking points (``planner place``).

    Raises
    ------
    InputError
        With the file, field and id of the first problem found.
    """
    try:
        instance = _parse_instance(data)  # the constructor checks the invariants
        if require_reachable:
            check_reachable(instance)
    except InputError as err:
        raise err.with_file(source) from None
    return instance


def _parse_instance(data: Any) -> Instance:
    """The instance of ``data``; its parts are read in file order, so errors come in it."""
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


def instance_to_dict(instance: Instance) -> dict[str, Any]:
    """The spec's JSON form of an instance, every default written out."""
    return {
        "schema_version": instance.schema_version,
        "name": instance.name,
        "trucks": [
            {"id": t.id, "start": list(t.start), "end": list(t.end), "drones": t.drones}
            for t in instance.trucks
        ],
        "truck_speed_kmh": instance.truck_speed_kmh,
        "road_factor": instance.road_factor,
        "drone": {
            "speed_kmh": instance.drone.speed_kmh,
            "max_flight_min": instance.drone.max_flight_min,
            "handling_min": instance.drone.handling_min,
        },
        "parking_points": [{"id": p.id, "x": p.x, "y": p.y} for p in instance.parking_points],
        "customers": [
            {"id": c.id, "x": c.x, "y": c.y, "reward": c.reward}
            | ({"parking_point": c.parking_point} if c.parking_point is not None else {})
            for c in instance.customers
        ],
        "obstacles": [
            {"id": o.id, "polygon": [list(v) for v in o.polygon]} for o in instance.obstacles
        ],
        "reward_decay": {"horizon_min": instance.reward_decay_horizon_min},
        "balance_tolerance": instance.balance_tolerance,
        "objective": {
            "reward": instance.objective.reward,
            "delivery_time": instance.objective.delivery_time,
            "makespan": instance.objective.makespan,
            "flight_time": instance.objective.flight_time,
        },
    }


def load_instance(path: str | os.PathLike[str], *, require_reachable: bool = True) -> Instance:
    """Read and validate an instance file (spec section 2)."""
    return parse_instance(read_json(path), source=str(path), require_reachable=require_reachable)


def save_instance(instance: Instance, path: str | os.PathLike[str]) -> None:
    """Write an instance atomically as JSON."""
    write_json_atomic(path, instance_to_dict(instance))


# -- solutions -------------------------------------------------------------------------------
def parse_solution(data: Any, *, source: str = "") -> Solution:
    """Build a :class:`Solution` from decoded JSON (spec section 3).

    Only shape and types are checked here; whether the plan is feasible is the
    evaluator's business (:func:`planner.evaluation.evaluator.evaluate`).
    """
    try:
        return _parse_solution(data)
    except InputError as err:
        raise err.with_file(source) from None


def _parse_solution(data: Any) -> Solution:
    top = FieldReader(data, "")
    version = top.integer("schema_version") if top.has("schema_version") else SCHEMA_VERSION
    if version != SCHEMA_VERSION:
        raise InputError(
            f"unsupported schema version {version} (expected 1)", field="schema_version"
        )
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
    sorties = []
    for i, item in enumerate(top.items("sorties")):
        where = f"sorties[{i}]"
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
        sorties.append(
            Sortie(
                truck=r.string("truck"),
                drone=r.integer("drone"),
                parking_point=r.string("parking_point"),
                customer=customer,
                flight_min=flight,
                path=path,
                extra={k: v for k, v in item.items() if k not in _SORTIE_FIELDS},
            )
        )
    return Solution(
        instance=top.string("instance"),
        method=top.string("method") if top.has("method") else "unknown",
        routes=tuple(routes),
        sorties=tuple(sorties),
        extra={k: v for k, v in data.items() if k not in _SOLUTION_FIELDS},
    )


def solution_to_dict(solution: Solution) -> dict[str, Any]:
    """The spec's JSON form of a solution; extra fields are kept."""
    sorties = []
    for s in solution.sorties:
        item: dict[str, Any] = {
            "truck": s.truck,
            "drone": s.drone,
            "parking_point": s.parking_point,
            "customer": s.customer,
        }
        if s.flight_min is not None:
            item["flight_min"] = s.flight_min
        if s.path is not None:
            item["path"] = [list(p) for p in s.path]
        item.update(s.extra)
        sorties.append(item)
    out: dict[str, Any] = {
        "schema_version": solution.schema_version,
        "instance": solution.instance,
        "method": solution.method,
        "routes": [{"truck": r.truck, "stops": list(r.stops)} for r in solution.routes],
        "sorties": sorties,
    }
    out.update(solution.extra)
    return out


def load_solution(path: str | os.PathLike[str]) -> Solution:
    """Read a solution file."""
    return parse_solution(read_json(path), source=str(path))


def save_solution(solution: Solution, path: str | os.PathLike[str]) -> None:
    """Write a solution atomically as JSON."""
    write_json_atomic(path, solution_to_dict(solution))
