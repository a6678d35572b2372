"""An Instance checks its own invariants when constructed, and replace() does too."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from planner.model.errors import InputError
from planner.model.instance import Customer, DroneSpec, Instance, Objective, Obstacle, Truck
from planner.model.validation import check_reachable
from tests.helpers import WALL, line_instance

BASE = line_instance()
C0, C1, C2 = BASE.customers


def _broken(**changes: object) -> InputError:
    with pytest.raises(InputError) as info:
        replace(BASE, **changes)  # type: ignore[arg-type]
    return info.value


@pytest.mark.parametrize(
    ("changes", "field", "item_id"),
    [
        ({"customers": (C0, replace(C1, id="c0"), C2)}, "customers[1].id", "c0"),
        ({"parking_points": (BASE.parking_points[0],) * 2}, "parking_points[1].id", "p0"),
        (
            {"customers": (C0, C1, replace(C2, parking_point="p9"))},
            "customers[2].parking_point",
            "c2",
        ),
        ({"truck_speed_kmh": -40.0}, "truck_speed_kmh", None),
        ({"truck_speed_kmh": math.inf}, "truck_speed_kmh", None),
        ({"road_factor": 0.9}, "road_factor", None),
        ({"drone": DroneSpec(speed_kmh=0.0)}, "drone.speed_kmh", None),
        ({"drone": DroneSpec(handling_min=-1.0)}, "drone.handling_min", None),
        ({"reward_decay_horizon_min": 0.0}, "reward_decay.horizon_min", None),
        ({"balance_tolerance": -0.1}, "balance_tolerance", None),
        ({"objective": Objective(makespan=-1.0)}, "objective.makespan", None),
        ({"trucks": ()}, "trucks", None),
        ({"trucks": (Truck("t0", (0.0, 0.0), (0.0, 0.0), 0),)}, "trucks[0].drones", "t0"),
        ({"trucks": (Truck("t0", (0.0, math.nan), (0.0, 0.0), 1),)}, "trucks[0].start[1]", "t0"),
        ({"customers": (C0, replace(C1, reward=-1.0), C2)}, "customers[1].reward", "c1"),
        ({"customers": (C0, replace(C1, x=math.nan), C2)}, "customers[1].x", "c1"),
        ({"obstacles": (Obstacle("o0", ((0.0, 0.0), (1.0, 1.0))),)}, "obstacles[0].polygon", "o0"),
        (
            {"obstacles": (Obstacle("bow", ((0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0))),)},
            "obstacles[0].polygon",
            "bow",
        ),
        ({"obstacles": (WALL, replace(WALL, polygon=WALL.polygon))}, "obstacles[1].id", "wall"),
        (
            {"obstacles": (Obstacle("box", ((2.5, 0.5), (3.5, 0.5), (3.5, 1.5), (2.5, 1.5))),)},
            "customers[0]",
            "c0",
        ),
        (
            {"obstacles": (Obstacle("box", ((5.5, -0.5), (6.5, -0.5), (6.5, 0.2), (5.5, 0.2))),)},
            "parking_points[1]",
            "p1",
        ),
    ],
)
def test_replace_that_breaks_an_invariant_names_field_and_id(changes, field, item_id):
    err = _broken(**changes)
    assert (err.field, err.id) == (field, item_id)
    assert f"'{field}'" in str(err)
    if item_id is not None:
        assert repr(item_id) in str(err)


def test_constructor_checks_too():
    with pytest.raises(InputError) as info:
        Instance(
            name="dup",
            trucks=BASE.trucks,
            parking_points=BASE.parking_points,
            customers=(Customer("c0", 3.0, 1.0), Customer("c0", 3.0, 2.0)),
        )
    assert (info.value.field, info.value.id) == ("customers[1].id", "c0")


def test_valid_variants_are_accepted():
    block = Obstacle("block", ((4.0, -1.0), (5.0, -1.0), (5.0, 1.0), (4.0, 1.0)))
    assert replace(BASE, obstacles=(block,), balance_tolerance=0.0).obstacles == (block,)
    # a point on an obstacle's boundary is outside it
    edge = replace(BASE, customers=(C0, C1, replace(C2, x=6.0, y=0.5)), obstacles=(
        Obstacle("edge", ((6.0, 0.5), (7.0, 0.5), (7.0, 1.5), (6.0, 1.5))),
    ))  # fmt: skip
    assert len(edge.obstacles) == 1
    assert replace(BASE) == BASE


def test_reachability_is_checked_apart():
    far = replace(BASE, customers=(C0, C1, replace(C2, y=50.0)))  # constructing is fine
    with pytest.raises(InputError) as info:
        check_reachable(far)
    assert (info.value.field, info.value.id) == ("customers[2].parking_point", "c2")
    check_reachable(BASE)
    # without parking points (what ``planner place`` reads) only reachability fails
    bare = replace(BASE, parking_points=(), customers=tuple(
        replace(c, parking_point=None) for c in BASE.customers
    ))  # fmt: skip
    with pytest.raises(InputError, match="no parking point is within drone range"):
        check_reachable(bare)


def test_point_inside_an_obstacle_names_that_obstacle():
    far = Obstacle("far", ((10.0, 10.0), (11.0, 10.0), (11.0, 11.0), (10.0, 11.0)))
    box = Obstacle("box", ((5.5, 0.3), (6.5, 0.3), (6.5, 0.7), (5.5, 0.7)))
    err = _broken(obstacles=(far, box))
    assert (err.field, err.id) == ("customers[2]", "c2")
    assert "inside obstacle 'box'" in str(err)
