"""JSON files of instances and solutions: load, parse, write.

Reading is strict (:mod:`planner.io.readers`): unknown fields, wrong types and non-finite
numbers are errors that name the file, the field and the id (spec section 2). The
instance's own rules (numbers in range, unique ids, references, polygons) are checked when
the :class:`Instance` is constructed (:mod:`planner.model.invariants`), and reachability by
:func:`planner.model.validation.check_reachable`; errors from both name the file too.
Writing writes every default out, atomically (:mod:`planner.io.files`).
"""

from __future__ import annotations

import os
from typing import Any

from planner.io.files import read_json, write_json_atomic
from planner.io.readers import read_instance, read_solution
from planner.model.errors import InputError
from planner.model.instance import Instance
from planner.model.solution import Solution
from planner.model.validation import check_reachable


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
        instance = read_instance(data)  # the constructor checks the invariants
        if require_reachable:
            check_reachable(instance)
    except InputError as err:
        raise err.with_file(source) from None
    return instance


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
        return read_solution(data)
    except InputError as err:
        raise err.with_file(source) from None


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
