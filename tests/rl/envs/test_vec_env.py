"""The SB3 VecEnv adapter: one slot per drone, truncation, terminal observations, seeding."""

from __future__ import annotations

import dataclasses

import numpy as np

from rl.envs.vec_env import DroneVecEnv
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.drone_sim import DONE
from rl.sim.observations import global_size, local_size

S = PAPER_SCENARIOS["paper-s"]
#: These tests step with discrete action indices (the continuous VecEnv: test_continuous_api).
D8 = EnvOptions(actions="8dir")


def test_slots_truncation_and_episode_info_per_copy() -> None:
    short = dataclasses.replace(S, max_steps=5)
    venv = DroneVecEnv([short, short], D8, seed=0)
    assert venv.num_envs == 8
    obs = venv.reset()
    assert obs.shape == (8, local_size(D8) + global_size(D8))
    for _ in range(4):
        obs, rew, dones, infos = venv.step(np.zeros(8, dtype=int))
        assert not dones.any() and rew.shape == (8,)
    obs, _rew, dones, infos = venv.step(np.zeros(8, dtype=int))
    assert dones.all()
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert all(info["terminal_observation"].shape == obs.shape[1:] for info in infos)
    episodes = [i for i, info in enumerate(infos) if "episode" in info]
    assert episodes == [0, 4]  # once per env copy, not per drone
    venv.close()


def test_seeding_reproduces_layouts() -> None:
    a = DroneVecEnv([S, S], D8)
    b = DroneVecEnv([S, S], D8)
    a.seed(42)
    b.seed(42)
    oa, ob = a.reset(), b.reset()
    assert np.array_equal(oa, ob)
    assert not np.array_equal(oa[:4], oa[4:])  # the copies differ from each other
    b.seed(43)
    assert not np.array_equal(oa, b.reset())


def test_finished_drones_are_zero_reward_noop_slots() -> None:
    venv = DroneVecEnv([S], D8, seed=1)
    venv.reset()
    sim = venv.sims[0]
    sim.status[2] = DONE
    for _ in range(3):
        _, rew, dones, _ = venv.step(np.full(4, 4))
        assert rew[2] == 0.0 and not dones.any()
