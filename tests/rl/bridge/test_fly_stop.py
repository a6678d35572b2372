"""fly_stop on a real planner stop: valid paths by the evaluator's own rules."""

from __future__ import annotations

import math

import pytest

import rl
from planner.evaluation.evaluator import evaluate
from planner.model.errors import InputError
from planner.model.instance import Customer, DroneSpec, Instance, Obstacle, ParkingPoint, Truck
from planner.model.solution import Route, Solution, Sortie
from rl.bridge.fly_stop import FlownSortie, fly_stop


def _instance() -> Instance:
    return Instance(
        name="fly-test",
        trucks=(Truck("t0", (0.0, 0.0), (0.0, 0.0), 3),),
        parking_points=(ParkingPoint("p0", 5.0, 5.0),),
        customers=(
            Customer("c0", 5.9, 5.1),
            Customer("c1", 4.3, 5.6),
            Customer("c2", 5.2, 4.1),
            Customer("c3", 6.0, 5.9),
        ),
        obstacles=(Obstacle("o0", ((5.3, 4.7), (5.55, 4.7), (5.55, 5.5), (5.3, 5.5))),),
        drone=DroneSpec(60.0, 30.0, 1.0),
        balance_tolerance=None,
    )


@pytest.fixture(scope="module")
def policy() -> rl.agents.policy.SharedPolicy:  # type: ignore[name-defined]
    return rl.load_policy()


def _check(inst: Instance, flown: list[FlownSortie]) -> None:
    sorties = tuple(
        Sortie("t0", f.drone, "p0", f.customer, f.flight_min, f.path) for f in flown if f.success
    )
    sol = Solution(inst.name, "rl", (Route("t0", ("p0",)),), sorties)
    ev = evaluate(inst, sol)
    bad = [v for v in ev.violations if v.code in ("bad_path", "too_fast", "endurance")]
    assert not bad, bad
    for f in flown:
        if f.success:
            assert math.dist(f.path[0], (5.0, 5.0)) <= 1e-3
            assert math.dist(f.path[-1], (5.0, 5.0)) <= 1e-3
            assert inst.geometry.path_incursion(f.path) is None
            assert f.flight_min >= inst.shortest_flight_min("p0", f.customer) - 1e-9


def test_fly_stop_policy_chooses(policy: object) -> None:
    inst = _instance()
    flown = fly_stop(policy, inst, "p0", 3, ["c0", "c1", "c2", "c3"], seed=0)  # type: ignore[arg-type]
    assert [f.customer for f in flown] == ["c0", "c1", "c2", "c3"]
    assert sum(f.success for f in flown) >= 3
    _check(inst, flown)


def test_fly_stop_forced_assignment(policy: object) -> None:
    inst = _instance()
    assign = {"c0": 0, "c1": 1, "c2": 1, "c3": 0}
    flown = fly_stop(policy, inst, "p0", 2, list(assign), assignment=assign)  # type: ignore[arg-type]
    assert sum(f.success for f in flown) >= 3
    for f in flown:
        if f.success:
            assert f.drone == assign[f.customer]
    _check(inst, flown)


def test_fly_stop_bad_input(policy: object) -> None:
    inst = _instance()
    with pytest.raises(InputError) as err:
        fly_stop(policy, inst, "nowhere", 2, ["c0"])  # type: ignore[arg-type]
    assert err.value.field == "parking_point"
    with pytest.raises(InputError):
        fly_stop(policy, inst, "p0", 2, ["c0", "zz"])  # type: ignore[arg-type]
    with pytest.raises(InputError):
        fly_stop(policy, inst, "p0", 2, ["c0"], assignment={"c0": 5})  # type: ignore[arg-type]


class _Always:
    """A dummy policy that always takes one action."""

    def __init__(self, action: int) -> None:
        self.action = action
        self.options = rl.EnvOptions(actions="8dir")

    def act(self, obs_batch: object, deterministic: bool = True) -> object:
        import numpy as np

        return np.full(len(obs_batch), self.action)  # type: ignore[arg-type]


def test_fly_stop_reports_failures() -> None:
    inst = _instance()
    hover = fly_stop(_Always(0), inst, "p0", 2, ["c0", "c1"], retries=0)  # type: ignore[arg-type]
    assert [f.success for f in hover] == [False, False]
    assert all(f.path == () and f.drone == -1 for f in hover)
    # Always east: c0 (0.9 km east, 0.1 km north) is missed, the drones fly off and are lost.
    east = fly_stop(_Always(4), inst, "p0", 1, ["c0"], retries=0)  # type: ignore[arg-type]
    assert not east[0].success


def test_fly_stop_delivered_but_lost_is_a_failure() -> None:
    import dataclasses

    from planner.model.instance import Customer

    inst = dataclasses.replace(_instance(), obstacles=(), customers=(Customer("e", 5.5, 5.0),))
    flown = fly_stop(_Always(4), inst, "p0", 1, ["e"], retries=0)  # type: ignore[arg-type]
    f = flown[0]
    assert f.drone == 0 and not f.success
    assert f.delivered_min == pytest.approx(1.0 + 0.5)  # handling 1 min, then 0.5 km at 1 km/min
    assert len(f.path) >= 2 and math.dist(f.path[0], (5.0, 5.0)) < 1e-9
    assert any(math.dist(p, (5.5, 5.0)) < 1e-9 for p in f.path)
