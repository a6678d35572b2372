"""The MAPPO-style policy: the actor sees only its local part, the central critic the global."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

from rl.agents.policy import MappoPolicy, SharedPolicy
from rl.envs.vec_env import DroneVecEnv
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.observations import local_size


def _model(critic: str) -> PPO:
    opt = EnvOptions()
    venv = DroneVecEnv([PAPER_SCENARIOS["paper-s"]], opt, seed=0)
    kwargs = {"local_dim": local_size(opt), "n_actions": 9, "critic": critic}
    return PPO(MappoPolicy, venv, n_steps=16, batch_size=16, policy_kwargs=kwargs, seed=0)


@pytest.mark.parametrize("critic", ["central", "local"])
def test_actor_blind_to_global_state(critic: str) -> None:
    model = _model(critic)
    pol = model.policy
    assert isinstance(pol, MappoPolicy)
    obs = th.as_tensor(model.env.reset())
    ld = pol.local_dim
    other = obs.clone()
    other[:, ld:] = th.randn_like(other[:, ld:]) * 3
    with th.no_grad():
        d1 = pol.get_distribution(obs).distribution.probs  # type: ignore[union-attr]
        d2 = pol.get_distribution(other).distribution.probs  # type: ignore[union-attr]
        v1, v2 = pol.predict_values(obs), pol.predict_values(other)
    assert th.allclose(d1, d2)
    if critic == "central":
        assert not th.allclose(v1, v2)
        assert pol.vf_features_extractor.features_dim == obs.shape[1]
    else:
        assert th.allclose(v1, v2)
        assert pol.vf_features_extractor.features_dim == ld
    assert pol.pi_features_extractor.features_dim == ld


def test_mask_removes_blocked_actions() -> None:
    model = _model("central")
    pol = model.policy
    assert isinstance(pol, MappoPolicy)
    obs = th.as_tensor(model.env.reset())
    ld, na = pol.local_dim, pol.n_actions
    obs[:, ld - na : ld] = 0.0
    obs[:, ld - na] = 1.0  # only hover allowed
    with th.no_grad():
        probs = pol.get_distribution(obs).distribution.probs  # type: ignore[union-attr]
    assert th.allclose(probs[:, 0], th.ones(len(obs)))
    shared = SharedPolicy(pol, EnvOptions())
    assert (shared.act(obs[:, :ld].numpy()) == 0).all()
    assert (shared.act(obs.numpy(), deterministic=False) == 0).all()


def test_shared_policy_any_batch_size() -> None:
    model = _model("central")
    assert isinstance(model.policy, MappoPolicy)
    shared = SharedPolicy(model.policy, EnvOptions())
    for n in (1, 4, 37):
        obs = np.zeros((n, model.policy.local_dim), dtype=np.float32)
        obs[:, -9:] = 1.0
        act = shared.act(obs)
        assert act.shape == (n,) and ((act >= 0) & (act < 9)).all()
