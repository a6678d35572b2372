"""Parking-point placement: SOCP median, obstacle escape, ranges, candidates."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.instances.generate import generate, preset_config
from planner.instances.placement import geometric_median, place_parking_points, weiszfeld
from planner.io.json_io import load_instance, save_instance
from planner.model.errors import InputError
from planner.model.instance import Customer, DroneSpec, Instance, Obstacle, ParkingPoint, Truck
from planner.planning.plan_data import plan_data


def _check_placed(inst: Instance) -> None:
    geo = inst.geometry
    limit = inst.max_flight_km + 1e-9
    for p in inst.parking_points:
        assert geo.containing_obstacle(p.xy) is None
    for c in inst.customers:
        assert c.parking_point is not None
        p = inst.parking_points[inst.parking_index[c.parking_point]]
        assert geo.distance(p.xy, c.xy) <= limit


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(3, 30))
def test_socp_matches_weiszfeld(seed: int, n: int) -> None:
    pts = np.random.default_rng(seed).uniform(-5, 5, size=(n, 2))
    x = geometric_median(pts)
    # Weiszfeld creeps near data points: run it to convergence to serve as the reference.
    y = weiszfeld(pts, iters=50_000, tol=1e-13)
    cost = lambda z: float(np.hypot(*(pts - z).T).sum())  # noqa: E731
    assert np.hypot(*(x - y)) < 1e-4 or abs(cost(x) - cost(y)) < 1e-9
    assert cost(x) <= cost(y) + 1e-7


def test_placement_generated_instance() -> None:
    inst = generate(dataclasses.replace(preset_config("paper-s"), fixed_parking=False), 0)
    res = place_parking_points(inst, seed=0)
    _check_placed(res.instance)
    assert res.flight_km_before is not None
    assert res.flight_km_after <= res.flight_km_before
    again = place_parking_points(inst, seed=0)
    assert again.instance == res.instance


def test_placement_without_parking_points(tmp_path: Path) -> None:
    inst = generate(preset_config("paper-s"), 1)
    bare = dataclasses.replace(
        inst,
        parking_points=(),
        customers=tuple(dataclasses.replace(c, parking_point=None) for c in inst.customers),
    )
    path = tmp_path / "bare.json"
    save_instance(bare, path)
    loaded = load_instance(path, require_reachable=False)
    res = place_parking_points(loaded)
    assert res.flight_km_before is None
    _check_placed(res.instance)
    assert plan_data(res.instance).n_parking == len(res.instance.parking_points)


def _ring_instance(obstacle: bool) -> Instance:
    """Customers around the origin; the median (origin) lies inside a square obstacle."""
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    custs = tuple(
        Customer(f"c{i}", float(np.round(2.0 * np.cos(a), 3)), float(np.round(2.0 * np.sin(a), 3)))
        for i, a in enumerate(angles)
    )
    obs = (
        (Obstacle("o0", ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5))),) if obstacle else ()
    )
    return Instance(
        name="ring",
        trucks=(Truck("t0", (5.0, 5.0), (5.0, 5.0), 2),),
        parking_points=(),
        customers=custs,
        obstacles=obs,
        drone=DroneSpec(speed_kmh=60.0, max_flight_min=8.0, handling_min=1.0),
    )


def test_median_moved_out_of_obstacle() -> None:
    res = place_parking_points(_ring_instance(True))
    _check_placed(res.instance)
    (p,) = res.instance.parking_points
    assert max(abs(p.x), abs(p.y)) == pytest.approx(0.5, abs=1e-3)
    free = place_parking_points(_ring_instance(False))
    (q,) = free.instance.parking_points
    assert np.hypot(q.x, q.y) < 1e-5


def test_snap_to_candidates() -> None:
    cands = [(0.6, 0.0), (0.0, 0.7), (3.0, 3.0), (-2.0, 0.0)]
    res = place_parking_points(_ring_instance(True), candidates=cands)
    _check_placed(res.instance)
    (p,) = res.instance.parking_points
    assert p.xy == (0.6, 0.0)


def test_max_points_too_small() -> None:
    inst = _ring_instance(False)
    spread = dataclasses.replace(
        inst,
        customers=(*inst.customers, Customer("far", 30.0, 30.0)),
        drone=DroneSpec(max_flight_min=8.0),
    )
    with pytest.raises(InputError):
        place_parking_points(spread, max_points=1)
    res = place_parking_points(spread, max_points=3)
    _check_placed(res.instance)
    assert len(res.instance.parking_points) == 2


def test_fixed_customers_keep_their_points() -> None:
    inst = generate(preset_config("tiny"), 0)
    first = inst.customers[0]
    mixed = dataclasses.replace(
        inst,
        customers=(
            first,
            *(dataclasses.replace(c, parking_point=None) for c in inst.customers[1:]),
        ),
        parking_points=inst.parking_points,
    )
    res = place_parking_points(mixed)
    assert res.instance.customers[0].parking_point == first.parking_point
    assert any(p.id == first.parking_point for p in res.instance.parking_points)
    _check_placed(res.instance)
    assert isinstance(res.instance.parking_points[0], ParkingPoint)
