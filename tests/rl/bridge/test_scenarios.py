"""stop_scenario: one stop of a planner instance as an RL scenario."""

from __future__ import annotations

import pytest

from planner.model.errors import InputError
from planner.model.instance import Customer, DroneSpec, Instance, Obstacle, ParkingPoint, Truck
from rl.bridge.scenarios import stop_scenario


def _instance() -> Instance:
    return Instance(
        name="stop-test",
        trucks=(Truck("t0", (0.0, 0.0), (0.0, 0.0), 2),),
        parking_points=(ParkingPoint("p0", 5.0, 5.0),),
        customers=(Customer("c0", 5.9, 5.1, 7.0), Customer("c1", 4.3, 5.6)),
        obstacles=(Obstacle("o0", ((5.3, 4.7), (5.55, 4.7), (5.55, 5.5), (5.3, 5.5))),),
        drone=DroneSpec(60.0, 30.0, 1.0),
        balance_tolerance=None,
    )


def test_stop_scenario_carries_the_stop() -> None:
    inst = _instance()
    sc = stop_scenario(inst, "p0", 2, ["c1", "c0"], {"c0": 1, "c1": 0}, start_min=3.0)
    assert sc.name == "stop-test:p0" and sc.truck == (5.0, 5.0) and sc.n_drones == 2
    assert sc.customers == ((4.3, 5.6), (5.9, 5.1)) and sc.customer_ids == ("c1", "c0")
    assert sc.rewards == (inst.customers[1].reward, 7.0)
    assert sc.assignment == (0, 1) and sc.start_min == 3.0
    assert sc.obstacles == (inst.obstacles[0].polygon,)
    # twice the work of one drone flying everything, in 6 s steps, plus 50
    work = sum(1.0 + inst.shortest_flight_min("p0", c) for c in ("c0", "c1"))
    assert sc.max_steps == int(2.0 * (work + 30.0) / 0.1) + 50


@pytest.mark.parametrize(
    ("args", "assignment", "field"),
    [
        (("nowhere", 2, ["c0"]), None, "parking_point"),
        (("p0", 0, ["c0"]), None, "drones"),
        (("p0", 2, []), None, "customers"),
        (("p0", 2, ["c0", "c0"]), None, "customers"),
        (("p0", 2, ["zz"]), None, "customers"),
        (("p0", 2, ["c0", "c1"]), {"c0": 0}, "assignment"),
        (("p0", 2, ["c0"]), {"c0": 0, "c1": 1}, "assignment"),
        (("p0", 2, ["c0"]), {"c0": 5}, "assignment"),
    ],
)
def test_stop_scenario_rejects_bad_stops(
    args: tuple[str, int, list[str]], assignment: dict[str, int] | None, field: str
) -> None:
    with pytest.raises(InputError) as err:
        stop_scenario(_instance(), *args, assignment)
    assert err.value.field == field
