"""SharedPPO: the rollout's critic once per rollout and the update's two passes side by side
compute what SB3's PPO loop computes."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import VecNormalize

from rl.agents.policy import MappoPolicy
from rl.agents.turns import TurnGeometry
from rl.envs.vec_env import DroneVecEnv
from rl.sim.config import PAPER_SCENARIOS, EnvOptions, Scenario, ScenarioConfig
from rl.sim.observations import local_size
from rl.training.imitation import freeze_actor
from rl.training.ppo import SharedPPO

CONTINUOUS = EnvOptions(actions="continuous")
DISCRETE = EnvOptions(actions="8dir")
#: 2 drones a copy: fewer rows a step than the batched critic needs.
PAIR = ScenarioConfig("pair", 2, 3, 1, 30)
#: Episodes that end by the time limit within a 16-step rollout (the value bootstrap).
SHORT = ScenarioConfig("short", 4, 6, 2, 6)


def _model(opt: EnvOptions, scenarios: list[Scenario], critic: str = "central",
           **kw: object) -> SharedPPO:  # fmt: skip
    policy_kwargs: dict[str, object] = {"local_dim": local_size(opt), "critic": critic,
                                        "n_actions": opt.n_actions}  # fmt: skip
    if opt.continuous:
        speed = scenarios[0].drone.speed_kmh
        policy_kwargs |= {"actor_head": "pointer-turn", "k_customers": opt.k_customers,
                          "turn_geometry": TurnGeometry.of(opt, speed).as_tuple()}  # fmt: skip
    venv = VecNormalize(DroneVecEnv(scenarios, opt, seed=0), norm_obs=False, gamma=0.99)
    args = {"n_steps": 16, "batch_size": 64, "n_epochs": 2, "seed": 0, **kw}
    return SharedPPO(MappoPolicy, venv, policy_kwargs=policy_kwargs, **args)  # type: ignore[arg-type]


def _rollout(model: SharedPPO, sb3_loop: bool = False) -> None:
    """One rollout into the model's buffer, by SharedPPO's loop or SB3's."""
    model._setup_learn(model.n_steps * model.env.num_envs, callback=None)  # type: ignore[union-attr]
    callback = _NoCallback()
    callback.init_callback(model)
    collect = OnPolicyAlgorithm.collect_rollouts if sb3_loop else SharedPPO.collect_rollouts
    assert model.env is not None
    assert collect(model, model.env, callback, model.rollout_buffer, model.n_steps)


class _NoCallback(BaseCallback):
    def _on_step(self) -> bool:
        return True


@pytest.mark.parametrize("opt", [CONTINUOUS, DISCRETE], ids=["continuous", "8dir"])
def test_sample_actions_are_forwards_actions(opt: EnvOptions) -> None:
    """The actor-only rollout pass draws the same actions from the same random stream."""
    model = _model(opt, [PAPER_SCENARIOS["paper-s"]])
    policy = model.policy
    assert isinstance(policy, MappoPolicy)
    obs = th.as_tensor(model.env.reset())  # type: ignore[union-attr]
    with th.no_grad():
        th.manual_seed(5)
        actions, _, log_prob = policy(obs)
        th.manual_seed(5)
        again, again_log_prob = policy.sample_actions(obs)
    assert th.equal(actions, again) and th.equal(log_prob, again_log_prob)


@pytest.mark.parametrize(
    ("scenarios", "critic"),
    [([PAPER_SCENARIOS["paper-s"]] * 2, "central"), ([PAPER_SCENARIOS["paper-s"]] * 2, "local"),
     ([PAIR], "central"), ([SHORT] * 2, "central")],
    ids=["8-rows", "8-rows-local", "2-rows", "time-limits"],
)  # fmt: skip
def test_rollout_values_are_the_critics_values_step_by_step(
    scenarios: list[Scenario], critic: str
) -> None:
    """Each buffered value is the critic's value of that step's observation: the rollout's
    actions, rewards and observations are SB3's, and its values and advantages agree."""
    ours, theirs = _model(CONTINUOUS, scenarios, critic), _model(CONTINUOUS, scenarios, critic)
    th.manual_seed(1)
    _rollout(ours)
    th.manual_seed(1)
    _rollout(theirs, sb3_loop=True)
    a, b = ours.rollout_buffer, theirs.rollout_buffer
    # the rewards with the time limits' bootstrap gamma * V(terminal observation), exactly
    for name in ("observations", "actions", "rewards", "episode_starts", "log_probs"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    if scenarios[0] is SHORT:  # the bootstrap moved the rewards of the ends, and only those
        plain = _model(CONTINUOUS, scenarios, critic, gamma=0.0)  # adds 0 * V
        th.manual_seed(1)
        _rollout(plain)
        moved = a.rewards[:-1] != plain.rollout_buffer.rewards[:-1]
        ends = a.episode_starts[1:].astype(bool)  # a step whose next one starts an episode
        assert moved.sum() >= 8 and not (moved & ~ends).any()
    assert np.allclose(a.values, b.values, rtol=1e-6, atol=1e-6)
    assert np.allclose(a.advantages, b.advantages, rtol=1e-5, atol=1e-5)
    with th.no_grad():  # and each row is where it belongs (not a shifted or transposed copy)
        step = 7
        direct = ours.policy.predict_values(th.as_tensor(a.observations[step]))
    assert np.allclose(a.values[step], direct.numpy().ravel(), rtol=1e-6, atol=1e-6)
    assert not np.allclose(a.values[step], a.values[step + 1])


def _updated(model: SharedPPO, policy: MappoPolicy, update: str) -> list[th.Tensor]:
    """The parameters after one update of ``policy`` on the model's buffer."""
    model.policy = copy.deepcopy(policy)
    model._n_updates = 0
    np.random.seed(3)  # the buffer's minibatch order
    if update == "sb3":
        th.set_num_threads(model.update_threads)
        try:
            PPO.train(model)
        finally:
            th.set_num_threads(1)
    else:
        model.train()
    return [p.detach().clone() for p in model.policy.parameters()]


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("case", ["continuous", "8dir", "frozen-actor", "kl-stop"])
def test_update_gives_sb3s_parameters(case: str, threads: int) -> None:
    """The actor's and critic's backward passes, side by side (1 thread) or one after the
    other (2), leave the parameters and the log exactly as SB3's ``PPO.train``."""
    opt = DISCRETE if case == "8dir" else CONTINUOUS
    kw: dict[str, object] = {"target_kl": 1e-6} if case == "kl-stop" else {}
    model = _model(opt, [PAPER_SCENARIOS["paper-s"]] * 2, "central", **kw)
    model.update_threads = threads
    _rollout(model)
    start = model.policy
    assert isinstance(start, MappoPolicy)
    if case == "frozen-actor":
        freeze_actor(start, True)
    theirs = _updated(model, start, "sb3")
    their_log = dict(model.logger.name_to_value)
    ours = _updated(model, start, "ours")
    assert all(th.equal(x, y) for x, y in zip(theirs, ours, strict=True))
    assert dict(model.logger.name_to_value) == their_log
    moved = [not th.equal(x, y) for x, y in zip(theirs, start.parameters(), strict=True)]
    if case == "kl-stop":  # one step (the ratio starts at 1), then the KL limit stops it
        assert their_log["train/n_updates"] == 1 < model.n_epochs and all(moved)
    elif case == "frozen-actor":  # the critic moved, the actor did not
        assert any(moved) and not moved[0]
    else:
        assert all(moved)
    assert th.get_num_threads() == 1
    assert model.policy.mlp_extractor.value_net.backward_helper is None  # type: ignore[union-attr]


def test_seeded_training_follows_sb3s_loop() -> None:
    """Two rollouts and updates by SharedPPO and by SB3's own loop end at the same parameters
    (bit for bit on the 2-core test machine; allowed a rounding here for other CPUs)."""

    def trained(sb3_loop: bool) -> list[np.ndarray]:
        model = _model(CONTINUOUS, [PAPER_SCENARIOS["paper-s"]] * 2)
        if sb3_loop:
            model.collect_rollouts = OnPolicyAlgorithm.collect_rollouts.__get__(model)  # type: ignore[method-assign]
            model.train = PPO.train.__get__(model)  # type: ignore[method-assign]
        model.learn(2 * model.n_steps * model.env.num_envs)  # type: ignore[union-attr]
        return [p.detach().numpy().copy() for p in model.policy.parameters()]

    ours, theirs = trained(False), trained(True)
    assert all(np.allclose(x, y, rtol=0, atol=1e-6) for x, y in zip(ours, theirs, strict=True))
