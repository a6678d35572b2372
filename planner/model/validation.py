"""Reachability of an instance's customers, and the whole rule set at once.

The structural rules are checked whenever an :class:`Instance` is constructed
(:mod:`planner.model.invariants`). What is left is the expensive rule: every customer can
be served from its (or its nearest) parking point within the drone endurance. The
loaders and generators call :func:`check_reachable`; ``planner place`` reads instances
without parking points on purpose and skips it.
"""

from __future__ import annotations

from planner.model.assignment import assign_customers
from planner.model.errors import InputError
from planner.model.instance import Instance
from planner.model.invariants import check_invariants


def check_reachable(instance: Instance) -> None:
    """Raise :class:`InputError` for the first customer no parking point reaches in range."""
    if not instance.customers:
        return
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


def validate_instance(instance: Instance, *, require_reachable: bool = True) -> None:
    """Check every rule again: the invariants and, unless switched off, reachability.

    Construction already checked the invariants; this re-runs them for callers that want
    the whole rule set in one call (tests).
    """
    check_invariants(instance)
    if require_reachable:
        check_reachable(instance)
