"""Hand-built stops for the simulation tests, flown with any :class:`~rl.sim.config.EnvOptions`.

Like :func:`tests.helpers.make_sim`, with the action set explicit: the reward and scripted
tests step with discrete action indices (``"8dir"``), the continuous tests with commands.
"""

from __future__ import annotations

import dataclasses

from planner.model.instance import DroneSpec
from rl.sim.config import EnvOptions, RewardConfig, StopScenario
from rl.sim.drone_sim import FLYING, DroneSim
from rl.sim.world import from_stop
from tests.helpers import QUIET

#: A 0.4 x 0.4 km building east of the truck (0.1 .. 0.5, -0.2 .. 0.2).
BUILDING = ((0.1, -0.2), (0.5, -0.2), (0.5, 0.2), (0.1, 0.2))
#: The discrete action set the hand-built reward tests step with (0 hover, 1 N, 2 S, 3 W, 4 E).
DISCRETE = EnvOptions(actions="8dir")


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
    options: EnvOptions = DISCRETE,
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
    opt = dataclasses.replace(options, reward=reward)
    return DroneSim(from_stop(stop), opt, record=record)


def hand_sim(
    customers: list[tuple[float, float]],
    options: EnvOptions,
    drones: int = 1,
    obstacles: tuple[tuple[tuple[float, float], ...], ...] = (),
    handling_min: float = 0.0,
) -> DroneSim:
    """:func:`make_sim` with quiet rewards and the given options first."""
    return make_sim(customers, drones, obstacles, handling_min=handling_min, options=options)


def airborne(sim: DroneSim, i: int, x: float, y: float, carrying: bool) -> None:
    """Put drone ``i`` in the air at ``(x, y)`` (geodesics recomputed there)."""
    sim.status[i] = FLYING
    sim.carrying[i] = carrying
    sim.pos[i] = (x, y)
    sim.vel[i] = 0.0
    sim._gpos[i] = float("nan")
    sim.refresh()
