"""Semantic validation of an instance: ids, references, polygons, reachability."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from shapely import LinearRing, Polygon

from planner.model.errors import InputError
from planner.model.instance import Customer, Instance, ParkingPoint


def _unique(ids: Iterable[str], field: str) -> None:
    seen: set[str] = set()
    for i, item_id in enumerate(ids):
        if item_id in seen:
            raise InputError("duplicate id", field=f"{field}[{i}].id", id=item_id)
        seen.add(item_id)


def validate_instance(instance: Instance, *, require_reachable: bool = True) -> None:
    """Raise :class:`InputError` for the first rule the instance breaks.

    Rules: at least one truck; unique ids per kind; customers' parking points exist;
    obstacles are simple polygons with at least three vertices; no parking point or
    customer lies strictly inside an obstacle; and (unless ``require_reachable`` is
    false) every customer can be served within the drone endurance.
    """
    if not instance.trucks:
        raise InputError("at least one truck is required", field="trucks")
    _unique((t.id for t in instance.trucks), "trucks")
    _unique((p.id for p in instance.parking_points), "parking_points")
    _unique((c.id for c in instance.customers), "customers")
    _unique((o.id for o in instance.obstacles), "obstacles")

    for i, c in enumerate(instance.customers):
        if c.parking_point is not None and c.parking_point not in instance.parking_index:
            raise InputError(
                f"unknown parking point {c.parking_point!r}",
                field=f"customers[{i}].parking_point",
                id=c.id,
            )

    for i, o in enumerate(instance.obstacles):
        where = f"obstacles[{i}].polygon"
        if len(o.polygon) < 3:
            raise InputError(
                f"a polygon needs at least 3 vertices, got {len(o.polygon)}", field=where, id=o.id
            )
        ring = LinearRing(o.polygon)
        if not ring.is_simple or Polygon(o.polygon).area <= 0:
            raise InputError("polygon is self-intersecting or degenerate", field=where, id=o.id)

    geo = instance.geometry
    if instance.obstacles:
        located: tuple[tuple[str, Sequence[ParkingPoint | Customer]], ...] = (
            ("parking_points", instance.parking_points),
            ("customers", instance.customers),
        )
        for kind, items in located:
            for i, item in enumerate(items):
                hit = geo.containing_obstacle(item.xy)
                if hit is not None:
                    raise InputError(
                        f"lies strictly inside obstacle {instance.obstacles[hit].id!r}",
                        field=f"{kind}[{i}]",
                        id=item.id,
                    )

    if require_reachable and instance.customers:
        from planner.model.assignment import assign_customers

        stops = assign_customers(instance)
        for i, c in enumerate(instance.customers):
            if stops[c.id] is None:
                where = f"customers[{i}].parking_point" if c.parking_point else f"customers[{i}]"
                what = (
                    f"parking point {c.parking_point!r} is not"
                    if c.parking_point
                    else "no parking point is"
                )
                raise InputError(
                    f"{what} within drone range (round trip > max_flight_min "
                    f"{instance.drone.max_flight_min:g} min)",
                    field=where,
                    id=c.id,
                )
