"""One stop of a planner instance as an RL scenario.

Building a :class:`~rl.sim.config.StopScenario` from a planner
:class:`~planner.model.instance.Instance` reads the planner's road network (shortest
flights around obstacles), so it lives in the bridge, the one :mod:`rl` package that
reads the planner beyond its data model; :mod:`rl.sim` only knows the scenario itself.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from planner.model.errors import InputError
from planner.model.instance import Customer, Instance
from rl.sim.config import StopScenario


def stop_scenario(
    instance: Instance,
    parking_point_id: str,
    drones: int,
    customer_ids: Sequence[str],
    assignment: Mapping[str, int] | None = None,
    *,
    start_min: float = 0.0,
    dt_s: float = 6.0,
) -> StopScenario:
    """The stop ``parking_point_id`` of ``instance`` with ``drones`` drones.

    Parameters
    ----------
    instance
        A validated planner instance.
    parking_point_id
        Where the truck parks.
    drones
        Number of drones launched from the truck.
    customer_ids
        Customers served from this stop.
    assignment
        Optional ``customer id -> drone index`` forcing who serves whom.
    start_min
        Arrival time of the truck (for the reward decay).
    dt_s
        Step length, used to size ``max_steps`` to the work at this stop.

    Raises
    ------
    InputError
        Unknown parking point or customer, bad drone count or assignment.
    """
    if parking_point_id not in instance.parking_index:
        raise InputError("unknown parking point", field="parking_point", id=parking_point_id)
    if drones < 1:
        raise InputError("must be >= 1", field="drones", id=parking_point_id)
    custs = _customers(instance, parking_point_id, customer_ids)
    assign = _assignment(customer_ids, assignment)
    # Enough steps for every sortie flown one after another by one drone, twice over.
    spec = instance.drone
    work = sum(
        spec.handling_min + instance.shortest_flight_min(parking_point_id, c.id) for c in custs
    )
    steps = int(2.0 * (work + spec.max_flight_min) / (dt_s / 60.0)) + 50
    return StopScenario(
        name=f"{instance.name}:{parking_point_id}",
        truck=instance.parking_points[instance.parking_index[parking_point_id]].xy,
        n_drones=drones,
        customers=tuple(c.xy for c in custs),
        rewards=tuple(c.reward for c in custs),
        obstacles=tuple(o.polygon for o in instance.obstacles),
        drone=spec,
        horizon_min=instance.reward_decay_horizon_min,
        max_steps=steps,
        customer_ids=tuple(customer_ids),
        assignment=assign,
        start_min=start_min,
    )


def _customers(instance: Instance, pid: str, customer_ids: Sequence[str]) -> list[Customer]:
    """The stop's customers, each known and listed once."""
    if not customer_ids:
        raise InputError("no customers at this stop", field="customers", id=pid)
    if len(set(customer_ids)) != len(customer_ids):
        raise InputError("customer listed twice", field="customers", id=pid)
    custs = []
    for cid in customer_ids:
        if cid not in instance.customer_index:
            raise InputError("unknown customer", field="customers", id=cid)
        custs.append(instance.customers[instance.customer_index[cid]])
    return custs


def _assignment(
    customer_ids: Sequence[str], assignment: Mapping[str, int] | None
) -> tuple[int, ...] | None:
    """The drone of each customer in ``customer_ids`` order; exactly the stop's customers."""
    if assignment is None:
        return None
    missing = [c for c in customer_ids if c not in assignment]
    if missing:
        raise InputError("customer has no drone", field="assignment", id=missing[0])
    extra = [c for c in assignment if c not in set(customer_ids)]
    if extra:
        raise InputError("customer is not at this stop", field="assignment", id=extra[0])
    return tuple(int(assignment[c]) for c in customer_ids)
