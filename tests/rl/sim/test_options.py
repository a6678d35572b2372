"""Alternative action sets and dynamics, and the unmasked variant."""

from __future__ import annotations

import numpy as np
import pytest

import rl
from planner.model.errors import InputError
from rl.sim.config import EnvOptions
from rl.sim.drone_sim import FLYING
from rl.sim.observations import local_size


def test_four_direction_action_set() -> None:
    opt = EnvOptions(actions="4dir")
    env = rl.parallel_env("paper-s", seed=0, options=opt)
    env.reset(seed=0)
    assert env.action_space("drone_0").n == 5  # type: ignore[attr-defined]
    assert env.observation_space("drone_0").shape == (local_size(opt),)
    assert local_size(opt) == local_size(EnvOptions(actions="8dir")) - 4


def test_damped_dynamics_accelerate_gradually() -> None:
    opt = EnvOptions(actions="8dir", dynamics="damped")
    env = rl.DroneStopEnv("paper-s", seed=0, options=opt)
    env.reset(seed=0)
    sim = env.sim
    assert sim is not None
    sim.status[0] = FLYING
    sim.carrying[0] = True
    speeds = []
    for _ in range(4):
        before = sim.pos[0].copy()
        env.step(np.array([4, 0, 0, 0]))  # east
        speeds.append(float(np.hypot(*(sim.pos[0] - before))))
    assert speeds[0] < speeds[1] < speeds[2] < speeds[3] <= sim.step_km + 1e-12
    assert speeds[0] < 0.5 * sim.step_km


def test_unmasked_policy_input_still_has_mask_bits() -> None:
    env = rl.DroneStopEnv("paper-s", seed=0, options=EnvOptions(actions="8dir", action_mask=False))
    obs, info = env.reset(seed=0)
    assert np.array_equal(obs[:, -9:], info["action_mask"])


def test_more_rays_than_compass_directions_is_an_input_error() -> None:
    with pytest.raises(InputError, match="n_rays"):
        EnvOptions(n_rays=12)
    env = rl.parallel_env("paper-s", seed=0, options=EnvOptions(n_rays=4))
    obs, _ = env.reset(seed=0)
    assert obs["drone_0"].shape == (local_size(EnvOptions(n_rays=4)),)


def test_warm_up_compiles_the_step_and_observation_kernels() -> None:
    from rl.sim.kernels import observations as kernels_obs
    from rl.sim.kernels import step as kernels_sim

    rl.warm_up()
    assert kernels_sim.step.signatures
    assert kernels_obs.local_obs.signatures
