"""Shared helpers of the RL tests: hand-built stops and isolated reward weights."""

from __future__ import annotations

import pytest
import torch

from planner.model.instance import DroneSpec
from rl.sim.config import EnvOptions, RewardConfig, StopScenario
from rl.sim.drone_sim import DroneSim
from rl.sim.world import from_stop

torch.set_num_threads(1)

#: Only the term under test is non-zero.
QUIET = RewardConfig(
    approach_per_km=0.0, step_cost=0.0, proximity=0.0, collision=0.0, obstacle=0.0,
    redundant_visit=0.0, battery_loss=0.0, unreturned=0.0,
)  # fmt: skip


def make_sim(
    customers: list[tuple[float, float]],
    drones: int = 1,
    obstacles: tuple[tuple[tuple[float, float], ...], ...] = (),
    reward: RewardConfig = QUIET,
    handling_min: float = 0.0,
    max_flight_min: float = 30.0,
    horizon_min: float = 480.0,
    max_steps: int = 200,
    assignment: tuple[int, ...] | None = None,
    record: bool = False,
) -> DroneSim:
    """A stop at (0, 0) with 60 km/h drones (0.1 km per 6 s step)."""
    stop = StopScenario(
        name="hand",
        truck=(0.0, 0.0),
        n_drones=drones,
        customers=tuple(customers),
        rewards=tuple(10.0 for _ in customers),
        obstacles=obstacles,
        drone=DroneSpec(60.0, max_flight_min, handling_min),
        horizon_min=horizon_min,
        max_steps=max_steps,
        assignment=assignment,
    )
    return DroneSim(from_stop(stop), EnvOptions(reward=reward), record=record)


@pytest.fixture()
def quiet() -> RewardConfig:
    return QUIET
