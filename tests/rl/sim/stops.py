"""Hand-built stops for the simulation tests, with any :class:`~rl.sim.config.EnvOptions`."""

from __future__ import annotations

import dataclasses

from planner.model.instance import DroneSpec
from rl.sim.config import EnvOptions, StopScenario
from rl.sim.drone_sim import FLYING, DroneSim
from rl.sim.world import from_stop
from tests.helpers import QUIET

#: A 0.4 x 0.4 km building east of the truck (0.1 .. 0.5, -0.2 .. 0.2).
BUILDING = ((0.1, -0.2), (0.5, -0.2), (0.5, 0.2), (0.1, 0.2))


def hand_sim(
    customers: list[tuple[float, float]],
    options: EnvOptions,
    drones: int = 1,
    obstacles: tuple[tuple[tuple[float, float], ...], ...] = (),
    handling_min: float = 0.0,
    max_steps: int = 200,
) -> DroneSim:
    """A stop at (0, 0) with 60 km/h drones (0.1 km per 6 s step), quiet rewards."""
    stop = StopScenario(
        name="hand",
        truck=(0.0, 0.0),
        n_drones=drones,
        customers=tuple(customers),
        rewards=tuple(10.0 for _ in customers),
        obstacles=obstacles,
        drone=DroneSpec(60.0, 30.0, handling_min),
        horizon_min=480.0,
        max_steps=max_steps,
    )
    return DroneSim(from_stop(stop), dataclasses.replace(options, reward=QUIET))


def airborne(sim: DroneSim, i: int, x: float, y: float, carrying: bool) -> None:
    """Put drone ``i`` in the air at ``(x, y)`` (geodesics recomputed there)."""
    sim.status[i] = FLYING
    sim.carrying[i] = carrying
    sim.pos[i] = (x, y)
    sim.vel[i] = 0.0
    sim._gpos[i] = float("nan")
    sim.refresh()
