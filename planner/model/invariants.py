"""The structural rules every :class:`~planner.model.instance.Instance` obeys.

``Instance.__post_init__`` calls :func:`check_invariants`, so ``Instance(...)`` and
``dataclasses.replace(instance, ...)`` raise :class:`InputError` for the first rule they
break, naming the field (its path in the spec's JSON, e.g. ``customers[3].reward``) and
the id. The rules: numbers in range, at least one truck, unique ids per kind, customers'
parking points exist, obstacles are simple polygons with at least three vertices, and no
parking point or customer lies strictly inside an obstacle.

The reachability rule (every customer within drone range) needs the customer assignment
and is checked apart: :func:`planner.model.validation.check_reachable`.

This module imports the instance types only for type checking, because
:mod:`planner.model.instance` imports it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from numbers import Integral
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely import LinearRing, Polygon

from planner.model.errors import InputError

if TYPE_CHECKING:
    from planner.model.instance import Customer, Instance, ParkingPoint, Point


def check_invariants(instance: Instance) -> None:
    """Raise :class:`InputError` for the first structural rule ``instance`` breaks."""
    _check_settings(instance)
    _check_trucks(instance)
    _check_places(instance)
    _check_obstacle_polygons(instance)
    _unique((t.id for t in instance.trucks), "trucks")
    _unique((p.id for p in instance.parking_points), "parking_points")
    _unique((c.id for c in instance.customers), "customers")
    _unique((o.id for o in instance.obstacles), "obstacles")
    _check_references(instance)
    _check_outside_obstacles(instance)


# -- numbers ---------------------------------------------------------------------------------
def _number(
    value: float,
    field: str,
    id: str | None = None,
    *,
    minimum: float | None = None,
    positive: bool = False,
) -> None:
    """Finite, and ``> 0`` when ``positive``, and ``>= minimum`` when one is given."""
    if not math.isfinite(value):
        raise InputError(f"must be finite, got {value}", field=field, id=id)
    if positive and value <= 0:
        raise InputError(f"must be > 0, got {value}", field=field, id=id)
    if minimum is not None and value < minimum:
        raise InputError(f"must be >= {minimum}, got {value}", field=field, id=id)


def _point(xy: Point, field: str, id: str) -> None:
    _number(xy[0], f"{field}[0]", id)
    _number(xy[1], f"{field}[1]", id)


def _check_settings(instance: Instance) -> None:
    """Speeds, the road factor, the drone, the reward decay, the balance, the weights."""
    _number(instance.truck_speed_kmh, "truck_speed_kmh", positive=True)
    _number(instance.road_factor, "road_factor", minimum=1.0)
    drone = instance.drone
    _number(drone.speed_kmh, "drone.speed_kmh", positive=True)
    _number(drone.max_flight_min, "drone.max_flight_min", positive=True)
    _number(drone.handling_min, "drone.handling_min", minimum=0.0)
    _number(instance.reward_decay_horizon_min, "reward_decay.horizon_min", positive=True)
    if instance.balance_tolerance is not None:
        _number(instance.balance_tolerance, "balance_tolerance", minimum=0.0)
    w = instance.objective
    _number(w.reward, "objective.reward", minimum=0.0)
    _number(w.delivery_time, "objective.delivery_time", minimum=0.0)
    _number(w.makespan, "objective.makespan", minimum=0.0)
    _number(w.flight_time, "objective.flight_time", minimum=0.0)


def _check_trucks(instance: Instance) -> None:
    if not instance.trucks:
        raise InputError("at least one truck is required", field="trucks")
    for i, t in enumerate(instance.trucks):
        where = f"trucks[{i}]"
        _point(t.start, f"{where}.start", t.id)
        _point(t.end, f"{where}.end", t.id)
        if isinstance(t.drones, bool) or not isinstance(t.drones, Integral):
            raise InputError(
                f"must be an integer, got {t.drones!r}", field=f"{where}.drones", id=t.id
            )
        if t.drones < 1:
            raise InputError(f"must be >= 1, got {t.drones}", field=f"{where}.drones", id=t.id)


def _check_places(instance: Instance) -> None:
    """Parking points and customers: finite coordinates; rewards finite and >= 0."""
    for i, p in enumerate(instance.parking_points):
        _number(p.x, f"parking_points[{i}].x", p.id)
        _number(p.y, f"parking_points[{i}].y", p.id)
    for i, c in enumerate(instance.customers):
        where = f"customers[{i}]"
        _number(c.x, f"{where}.x", c.id)
        _number(c.y, f"{where}.y", c.id)
        _number(c.reward, f"{where}.reward", c.id, minimum=0.0)


# -- ids and references ----------------------------------------------------------------------
def _unique(ids: Iterable[str], field: str) -> None:
    seen: set[str] = set()
    for i, item_id in enumerate(ids):
        if item_id in seen:
            raise InputError("duplicate id", field=f"{field}[{i}].id", id=item_id)
        seen.add(item_id)


def _check_references(instance: Instance) -> None:
    """Every customer's ``parking_point`` names a parking point of the instance."""
    parking = {p.id for p in instance.parking_points}
    for i, c in enumerate(instance.customers):
        if c.parking_point is not None and c.parking_point not in parking:
            raise InputError(
                f"unknown parking point {c.parking_point!r}",
                field=f"customers[{i}].parking_point",
                id=c.id,
            )


# -- obstacles -------------------------------------------------------------------------------
def _check_obstacle_polygons(instance: Instance) -> None:
    """Finite vertices, at least three, forming a simple polygon of positive area."""
    for i, o in enumerate(instance.obstacles):
        where = f"obstacles[{i}].polygon"
        for j, vertex in enumerate(o.polygon):
            _point(vertex, f"{where}[{j}]", o.id)
        if len(o.polygon) < 3:
            raise InputError(
                f"a polygon needs at least 3 vertices, got {len(o.polygon)}", field=where, id=o.id
            )
        ring = LinearRing(o.polygon)
        if not ring.is_simple or Polygon(o.polygon).area <= 0:
            raise InputError("polygon is self-intersecting or degenerate", field=where, id=o.id)


def _check_outside_obstacles(instance: Instance) -> None:
    """No parking point or customer strictly inside an obstacle (its boundary is allowed).

    One vectorised test per obstacle finds the first such point; the geometry's own
    :meth:`~planner.model.geometry.FlightGeometry.containing_obstacle` names the obstacle.
    """
    if not instance.obstacles:
        return
    geo = instance.geometry
    located: list[tuple[str, int, ParkingPoint | Customer]] = [
        ("parking_points", i, p) for i, p in enumerate(instance.parking_points)
    ]
    located += [("customers", i, c) for i, c in enumerate(instance.customers)]
    if not located:
        return
    xy = np.array([item.xy for _, _, item in located], dtype=float)
    inside = np.zeros(len(xy), dtype=bool)
    for poly in geo.polygons:
        inside |= shapely.contains_xy(poly, xy[:, 0], xy[:, 1])
    for n in np.flatnonzero(inside):
        kind, i, item = located[int(n)]
        hit = geo.containing_obstacle(item.xy)
        if hit is not None:
            raise InputError(
                f"lies strictly inside obstacle {instance.obstacles[hit].id!r}",
                field=f"{kind}[{i}]",
                id=item.id,
            )
