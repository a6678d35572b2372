"""Shared fixtures: the spec's worked example and small hand-built instances."""

from __future__ import annotations

from pathlib import Path

import pytest

from planner.io.json_io import load_instance, load_solution
from planner.model.instance import (
    Customer,
    DroneSpec,
    Instance,
    Objective,
    Obstacle,
    ParkingPoint,
    Truck,
)
from planner.model.solution import Solution

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
SPEC_EXAMPLES = SHARED / "spec" / "examples"
DATA = Path(__file__).resolve().parent / "data"

#: For tests that read the spec's worked example directly (it lives outside the repo).
needs_spec = pytest.mark.skipif(
    not SPEC_EXAMPLES.exists(), reason="../shared/spec/examples is absent"
)


@pytest.fixture
def spec_instance() -> Instance:
    if not SPEC_EXAMPLES.exists():
        pytest.skip("../shared/spec/examples is absent")
    return load_instance(SPEC_EXAMPLES / "example.instance.json")


@pytest.fixture
def spec_solution() -> Solution:
    if not SPEC_EXAMPLES.exists():
        pytest.skip("../shared/spec/examples is absent")
    return load_solution(SPEC_EXAMPLES / "example.solution.json")


def line_instance(**changes: object) -> Instance:
    """One truck on a line: start (0,0), stops p0 (3,0) and p1 (6,0), end (0,0).

    Truck 60 km/h (1 min per km), drone 60 km/h, handling 1 min; customers c0, c1 at
    p0 (1 km and 2 km north) and c2 at p1 (0.5 km north).
    """
    base = Instance(
        name="line",
        trucks=(Truck("t0", (0.0, 0.0), (0.0, 0.0), 1),),
        parking_points=(ParkingPoint("p0", 3.0, 0.0), ParkingPoint("p1", 6.0, 0.0)),
        customers=(
            Customer("c0", 3.0, 1.0, 10.0, "p0"),
            Customer("c1", 3.0, 2.0, 20.0, "p0"),
            Customer("c2", 6.0, 0.5, 30.0, "p1"),
        ),
        obstacles=(),
        truck_speed_kmh=60.0,
        drone=DroneSpec(speed_kmh=60.0, max_flight_min=30.0, handling_min=1.0),
        reward_decay_horizon_min=100.0,
        balance_tolerance=None,
        objective=Objective(),
    )
    from dataclasses import replace

    return replace(base, **changes)  # type: ignore[arg-type]


@pytest.fixture
def line() -> Instance:
    return line_instance()


WALL = Obstacle("wall", ((2.0, -1.0), (4.0, -1.0), (4.0, 1.0), (2.0, 1.0)))
