"""The imitation warm start: the teacher's demonstrations, cloning the actor, the critic-only
start, and that the teacher flies straight and delivers."""

from __future__ import annotations

import numpy as np
import torch as th
from stable_baselines3 import PPO

from rl.agents.policy import MappoPolicy, SharedPolicy
from rl.envs.vec_env import DroneVecEnv
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.drone_sim import DroneSim
from rl.sim.observations import local_size
from rl.training.imitation import (
    actor_parameters,
    clone_actor,
    freeze_actor,
    nearest_commands,
    teacher_demos,
)

OPT = EnvOptions(actions="continuous")
S = PAPER_SCENARIOS["paper-s"]


def _model() -> PPO:
    venv = DroneVecEnv([S, S], OPT, seed=0)
    kwargs = {"local_dim": local_size(OPT), "n_actions": 0}
    return PPO(MappoPolicy, venv, n_steps=32, batch_size=64, n_epochs=2, policy_kwargs=kwargs,
               seed=0)  # fmt: skip


def test_demos_are_the_teachers_full_speed_commands() -> None:
    obs, act = teacher_demos([S], OPT, 600, seed=0)
    assert obs.shape == (len(act), local_size(OPT)) and act.shape[1] == 2 and len(act) >= 600
    norms = np.hypot(act[:, 0], act[:, 1])
    flying = norms > 0
    assert flying.mean() > 0.5 and np.allclose(norms[flying], 1.0, atol=1e-5)
    again, _ = teacher_demos([S], OPT, 600, seed=0)
    assert np.array_equal(obs, again)  # seeded


def test_cloned_actor_flies_the_demonstrated_commands() -> None:
    model = _model()
    pol = model.policy
    assert isinstance(pol, MappoPolicy)
    obs, act = teacher_demos([S], OPT, 4000, seed=1)
    shared = SharedPolicy(pol, OPT)
    before = float(np.mean((shared.act(obs) - act) ** 2))
    loss = clone_actor(pol, obs, act, epochs=30, batch_size=256)
    after = float(np.mean((shared.act(obs) - act) ** 2))
    assert loss < 0.2 * before and after < 0.2 * before, (before, loss, after)


def test_frozen_actor_is_left_by_a_ppo_update() -> None:
    model = _model()
    pol = model.policy
    assert isinstance(pol, MappoPolicy)
    actor = [p.detach().clone() for p in actor_parameters(pol)]
    critic = [p.detach().clone() for p in pol.mlp_extractor.value_net.parameters()]  # type: ignore[union-attr]
    freeze_actor(pol, True)
    model.learn(64)  # one rollout of 2 x 4 drones x 32 steps, one update
    assert all(th.equal(a, p) for a, p in zip(actor, actor_parameters(pol), strict=True))
    now = list(pol.mlp_extractor.value_net.parameters())  # type: ignore[union-attr]
    assert not all(th.equal(a, p) for a, p in zip(critic, now, strict=True))
    freeze_actor(pol, False)
    model.learn(64)
    assert not all(th.equal(a, p) for a, p in zip(actor, actor_parameters(pol), strict=True))


class _Teacher:
    name = "teacher"

    def reset(self, sim: DroneSim, rng: np.random.Generator) -> None:
        return None

    def actions(self, sim: DroneSim) -> np.ndarray:
        return nearest_commands(sim)


def test_teacher_delivers_everything_nearly_straight() -> None:
    row = evaluate_controller(_Teacher(), "paper-m", 3, options=OPT)
    assert row.delivered_pct == 100.0
    assert row.flight_ratio < 1.12  # the 8-direction staircase alone is 1.06; chasing: > 1.2
