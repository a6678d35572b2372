"""PettingZoo and Gymnasium API conformance, seeding, rendering and a light ``import rl``."""

from __future__ import annotations

import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import rl
from rl.sim.observations import local_size

D8 = rl.EnvOptions(actions="8dir")


def test_parallel_api_discrete() -> None:
    env = rl.parallel_env(scenario="paper-s", seed=3, options=D8)
    parallel_api_test(env, num_cycles=150)
    obs, infos = env.reset(seed=1)
    assert set(obs) == set(env.possible_agents) and len(obs) == 4
    assert infos["drone_0"]["action_mask"].shape == (9,)
    assert env.state().shape == env.state_space.shape


def test_default_is_continuous() -> None:
    env = rl.parallel_env(scenario="paper-s", seed=3)
    assert env.options.actions == "continuous"
    assert env.action_space("drone_0") == gymnasium.spaces.Box(-1, 1, (2,), dtype=np.float32)


def test_gymnasium_registration_and_check_env() -> None:
    env = gymnasium.make("TruckDrone/DroneStop-v0", scenario="paper-m")
    check_env(env.unwrapped)
    obs, _info = env.reset(seed=0)
    assert obs.shape == (8, local_size(rl.EnvOptions()))
    assert env.action_space.shape == (8, 2)
    discrete = gymnasium.make("TruckDrone/DroneStop-v0", scenario="paper-m", options=D8)
    check_env(discrete.unwrapped)
    assert discrete.action_space.shape == (8,)


def _trajectory(seed: int, options: rl.EnvOptions) -> list[np.ndarray]:
    env = rl.parallel_env(scenario="paper-s", seed=seed, options=options)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(0)
    out = []
    for _ in range(60):
        if options.continuous:
            acts = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        else:
            acts = {a: int(rng.integers(0, 9)) for a in env.agents}
        obs, rew, *_ = env.step(acts)
        if not env.agents:
            break
        out.append(np.concatenate([*obs.values(), np.array(list(rew.values()))]))
    return out


@pytest.mark.parametrize("actions", ["8dir", "continuous"])
def test_same_seed_same_trajectory(actions: str) -> None:
    opt = rl.EnvOptions(actions=actions)  # type: ignore[arg-type]
    a, b, c = _trajectory(7, opt), _trajectory(7, opt), _trajectory(8, opt)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=False))


def test_reset_draws_new_layouts_from_np_random() -> None:
    env = rl.DroneStopEnv("paper-s")
    env.reset(seed=5)
    first = env.sim.layout.customers.copy()  # type: ignore[union-attr]
    env.reset()
    second = env.sim.layout.customers.copy()  # type: ignore[union-attr]
    env.reset(seed=5)
    again = env.sim.layout.customers  # type: ignore[union-attr]
    assert not np.array_equal(first, second)
    assert np.array_equal(first, again)


def test_paper_layouts_obstacles_contain_no_point() -> None:
    for name, cfg in rl.PAPER_SCENARIOS.items():
        env = rl.DroneStopEnv(name, seed=0)
        for seed in range(3):
            env.reset(seed=seed)
            sim = env.sim
            assert sim is not None
            assert len(sim.layout.customers) == cfg.n_customers
            assert len(sim.layout.obstacles) == cfg.n_obstacles
            pts = np.vstack([sim.layout.customers, sim.layout.truck[None]])
            assert not sim.obstacles.contains(pts).any()


def test_render_rgb_array() -> None:
    env = rl.DroneStopEnv("paper-s", seed=0, render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img is not None and img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
    assert img.std() > 0  # something is drawn


def test_import_rl_is_light() -> None:
    code = "import sys, rl; print(any(m in sys.modules for m in ('torch', 'stable_baselines3')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
