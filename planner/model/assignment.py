"""Which parking point serves each customer (spec section 2).

A customer with ``parking_point`` is served from it. Every other customer goes to
the nearest parking point by drone flight distance, ties broken by id, among those
whose round trip fits the endurance.
"""

from __future__ import annotations

import math

import numpy as np

from planner.model.instance import Instance
from planner.model.tolerances import ENDURANCE_TOLERANCE_MIN


def assign_customers(instance: Instance) -> dict[str, str | None]:
    """Map each customer id to the parking point that serves it.

    The value is None for a customer that no allowed parking point reaches within
    ``max_flight_min``; a validated instance has none.
    """
    limit_km = (
        instance.max_flight_km * (1 + 1e-12)
        + ENDURANCE_TOLERANCE_MIN * instance.drone.speed_kmh / 120.0
    )
    geo = instance.geometry
    out: dict[str, str | None] = {}
    free = [c for c in instance.customers if c.parking_point is None]
    for c in instance.customers:
        if c.parking_point is not None:
            p = instance.parking_points[instance.parking_index[c.parking_point]]
            out[c.id] = c.parking_point if geo.distance(p.xy, c.xy) <= limit_km else None
    if not free:
        return out
    if not instance.parking_points:
        return out | {c.id: None for c in free}
    pxy = np.array([p.xy for p in instance.parking_points])
    ids = [p.id for p in instance.parking_points]
    for c in free:
        euclid = np.hypot(pxy[:, 0] - c.x, pxy[:, 1] - c.y)
        # Flight distance >= Euclidean distance, so candidates are scanned by the latter
        # and the scan stops once no remaining one can beat the best found.
        order = sorted(range(len(ids)), key=lambda j: (euclid[j], ids[j]))
        best: tuple[float, str] | None = None
        for j in order:
            if euclid[j] > limit_km or (best is not None and euclid[j] > best[0]):
                break
            d = geo.distance(tuple(pxy[j]), c.xy)  # type: ignore[arg-type]
            if d <= limit_km and (best is None or (d, ids[j]) < best):
                best = (d, ids[j])
        out[c.id] = best[1] if best is not None and math.isfinite(best[0]) else None
    return out
