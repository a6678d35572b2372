"""PettingZoo and Gymnasium API conformance, seeding, rendering and a light ``import rl``."""

from __future__ import annotations

import subprocess
import sys

import gymnasium
import numpy as np
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import rl
from rl.sim.observations import local_size


def test_parallel_api() -> None:
    env = rl.parallel_env(scenario="paper-s", seed=3)
    parallel_api_test(env, num_cycles=150)
    obs, infos = env.reset(seed=1)
    assert set(obs) == set(env.possible_agents) and len(obs) == 4
    assert infos["drone_0"]["action_mask"].shape == (9,)
    assert env.state().shape == env.state_space.shape


def test_gymnasium_registration_and_check_env() -> None:
    env = gymnasium.make("TruckDrone/DroneStop-v0", scenario="paper-m")
    check_env(env.unwrapped)
    obs, _info = env.reset(seed=0)
    assert obs.shape == (8, local_size(rl.EnvOptions()))
    assert env.action_space.shape == (8,)


def _trajectory(seed: int) -> list[np.ndarray]:
    env = rl.parallel_env(scenario="paper-s", seed=seed)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(0)
    out = []
    for _ in range(60):
        acts = {a: int(rng.integers(0, 9)) for a in env.agents}
        obs, rew, *_ = env.step(acts)
        if not env.agents:
            break
        out.append(np.concatenate([*obs.values(), np.array(list(rew.values()))]))
    return out


def test_same_seed_same_trajectory() -> None:
    a, b, c = _trajectory(7), _trajectory(7), _trajectory(8)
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
