"""The continuous-action interfaces: PettingZoo, Gymnasium and the training VecEnv."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import rl
from rl.envs.vec_env import DroneVecEnv
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.observations import global_size, local_size

CONT = EnvOptions(actions="continuous")
BOX = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)


def test_parallel_api_with_continuous_actions() -> None:
    env = rl.parallel_env(scenario="paper-s", seed=3, options=CONT)
    parallel_api_test(env, num_cycles=150)
    obs, infos = env.reset(seed=1)
    assert env.action_space("drone_0") == BOX
    assert obs["drone_0"].shape == (local_size(CONT),)
    assert infos["drone_0"] == {}  # no action mask for continuous commands


def test_gymnasium_env_with_continuous_actions_passes_check_env() -> None:
    env = rl.DroneStopEnv("paper-m", seed=0, options=CONT)
    check_env(env)
    assert env.action_space == spaces.Box(-1.0, 1.0, (8, 2), dtype=np.float32)
    obs, info = env.reset(seed=0)
    assert obs.shape == (8, local_size(CONT)) and "action_mask" not in info


def test_parallel_env_flies_the_commands_it_is_given() -> None:
    env = rl.parallel_env(scenario="paper-s", seed=0, options=CONT)
    env.reset(seed=0)
    sim = env.sim
    assert sim is not None
    for _ in range(12):  # handling, then one launch per step
        env.step({a: np.array([0.0, 1.0], dtype=np.float32) for a in env.agents})
    flying = np.nonzero(sim.status == 2)[0]
    assert len(flying) >= 1
    before = sim.pos.copy()
    env.step({a: np.array([0.6, -0.8], dtype=np.float32) for a in env.agents})
    moves = [sim.pos[i] - before[i] for i in flying]
    assert any(np.allclose(m, [0.06, -0.08], rtol=0, atol=1e-9) for m in moves)


def test_vec_env_takes_one_command_per_slot() -> None:
    venv = DroneVecEnv([PAPER_SCENARIOS["paper-s"]] * 2, CONT, seed=0)
    assert venv.action_space == BOX and venv.num_envs == 8
    obs = venv.reset()
    assert obs.shape == (8, local_size(CONT) + global_size(CONT))
    rng = np.random.default_rng(0)
    episodes = 0
    for _ in range(250):
        venv.step_async(rng.uniform(-1, 1, (8, 2)).astype(np.float32))
        obs, rews, _dones, infos = venv.step_wait()
        assert obs.shape == (8, venv.observation_space.shape[0]) and rews.shape == (8,)
        episodes += sum("episode" in i for i in infos)
    assert episodes >= 4  # 100-step episodes in two copies
