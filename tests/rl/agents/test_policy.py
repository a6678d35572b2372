"""The MAPPO-style policy: the actor sees only its local part, the central critic the global."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

from rl.agents.policy import LOG_STD_INIT, MappoPolicy, SharedPolicy, TanhMLP
from rl.envs.vec_env import DroneVecEnv
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.observations import local_size

#: The discrete 8-direction set (the default is continuous).
DISCRETE = EnvOptions(actions="8dir")


def _model(critic: str) -> PPO:
    opt = DISCRETE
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
    shared = SharedPolicy(pol, DISCRETE)
    assert (shared.act(obs[:, :ld].numpy()) == 0).all()
    assert (shared.act(obs.numpy(), deterministic=False) == 0).all()


def test_shared_policy_any_batch_size() -> None:
    model = _model("central")
    assert isinstance(model.policy, MappoPolicy)
    shared = SharedPolicy(model.policy, DISCRETE)
    for n in (1, 4, 37):
        obs = np.zeros((n, model.policy.local_dim), dtype=np.float32)
        obs[:, -9:] = 1.0
        act = shared.act(obs)
        assert act.shape == (n,) and ((act >= 0) & (act < 9)).all()


CONT = EnvOptions(actions="continuous")


def _continuous_model(critic: str = "central") -> PPO:
    venv = DroneVecEnv([PAPER_SCENARIOS["paper-s"]], CONT, seed=0)
    kwargs = {"local_dim": local_size(CONT), "n_actions": CONT.n_actions, "critic": critic}
    return PPO(MappoPolicy, venv, n_steps=16, batch_size=16, policy_kwargs=kwargs, seed=0)


@pytest.mark.parametrize("critic", ["central", "local"])
def test_gaussian_head_on_box_actions(critic: str) -> None:
    """A Box action space gets SB3's diagonal Gaussian with a state-independent log-std;
    the actor still sees only the local part, the critic the global state when central."""
    model = _continuous_model(critic)
    pol = model.policy
    assert isinstance(pol, MappoPolicy) and pol.continuous
    obs = th.as_tensor(model.env.reset())
    ld = pol.local_dim
    assert ld == local_size(CONT) == local_size(DISCRETE) - 9  # no mask block
    other = obs.clone()
    other[:, ld:] = th.randn_like(other[:, ld:]) * 3
    with th.no_grad():
        d1, d2 = pol.get_distribution(obs), pol.get_distribution(other)
        mean, std = d1.distribution.mean, d1.distribution.stddev  # type: ignore[union-attr]
        v1, v2 = pol.predict_values(obs), pol.predict_values(other)
    assert mean.shape == (len(obs), 2) and std.shape == (len(obs), 2)
    assert th.allclose(mean, d2.distribution.mean)  # type: ignore[union-attr]
    assert th.allclose(std, th.full_like(std, float(np.exp(LOG_STD_INIT))))  # every row
    assert th.allclose(v1, v2) == (critic == "local")


def test_continuous_actions_are_clipped_to_the_box() -> None:
    model = _continuous_model()
    pol = model.policy
    assert isinstance(pol, MappoPolicy)
    with th.no_grad():
        pol.action_net.bias.copy_(th.tensor([5.0, -0.25]))  # a mean far outside the box
        pol.action_net.weight.zero_()
    shared = SharedPolicy(pol, CONT)
    obs = np.random.default_rng(0).random((7, pol.local_dim)).astype(np.float32)
    act = shared.act(obs)
    assert act.shape == (7, 2) and act.dtype == np.float32
    assert np.allclose(act, [[1.0, -0.25]] * 7)  # the mean, clipped
    shared.seed(3)
    sampled = shared.act(obs, deterministic=False)
    assert sampled.shape == (7, 2) and (np.abs(sampled) <= 1.0).all()
    assert not np.allclose(sampled[:, 1], -0.25)  # really sampled
    shared.seed(3)
    assert np.array_equal(shared.act(obs, deterministic=False), sampled)  # seeded


def test_the_mlp_computes_the_bits_of_its_six_modules_and_keeps_their_names() -> None:
    th.manual_seed(0)
    mlp = TanhMLP(90, 64)
    x = th.randn(32, 90)
    x.requires_grad_()
    modules = th.nn.Sequential.forward(mlp, x)  # the layers one after the other
    assert th.equal(mlp(x), modules)
    (g_fast,) = th.autograd.grad(mlp(x).sum(), x)
    (g_modules,) = th.autograd.grad(th.nn.Sequential.forward(mlp, x).sum(), x)
    assert th.equal(g_fast, g_modules)
    assert list(mlp.state_dict()) == ["0.weight", "0.bias", "1.weight", "1.bias", "3.weight",
                                      "3.bias"]  # fmt: skip


def test_the_rollout_pass_runs_in_inference_mode_and_the_update_pass_does_not() -> None:
    model = _model("central")
    obs = th.as_tensor(np.zeros((3, model.observation_space.shape[0]), np.float32))
    with th.no_grad():
        actions, values, _ = model.policy(obs)
    assert actions.is_inference() and values.is_inference()
    values, log_prob, _ = model.policy.evaluate_actions(obs, actions.clone())
    assert not values.is_inference() and values.requires_grad and log_prob.requires_grad


@pytest.mark.parametrize("geometry", [(4.0, 0.02, 0.01, 0.05), None])
def test_the_torch_head_trains_after_a_rollout_step(
    geometry: tuple[float, float, float, float] | None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Where the compiled head does not apply (a GPU, other dtypes), the pointer-turn head is
    the torch one: its first call in a rollout step (inference mode) must not leave cached
    inference tensors that the update's backward pass then cannot save."""
    from rl.agents import head_kernel, heads

    monkeypatch.setattr(head_kernel, "compiled_head_applies", lambda head: False)
    heads._cos_sin.cache_clear()
    venv = DroneVecEnv([PAPER_SCENARIOS["paper-s"]], CONT, seed=0)
    kwargs = {"local_dim": local_size(CONT), "n_actions": CONT.n_actions,
              "actor_head": "pointer-turn", "turn_geometry": geometry}  # fmt: skip
    pol = PPO(MappoPolicy, venv, n_steps=16, batch_size=16, policy_kwargs=kwargs, seed=0).policy
    assert isinstance(pol, MappoPolicy)
    obs = th.as_tensor(venv.reset())
    with th.no_grad():
        actions, _ = pol.sample_actions(obs)  # the rollout's step, in inference mode
    log_prob, _ = pol.actor_log_prob(obs, actions.clone())
    log_prob.sum().backward()  # the update's pass
    grads = [p.grad for p in pol.parameters() if p.requires_grad]
    assert any(g is not None and bool(g.abs().sum() > 0) for g in grads)
    heads._cos_sin.cache_clear()
