"""The imitation warm start: the teacher's demonstrations, cloning the actor, the critic-only
start, and that the teacher flies straight and delivers."""

from __future__ import annotations

import math

import numpy as np
import torch as th
from stable_baselines3 import PPO

from rl.agents.policy import MappoPolicy, SharedPolicy
from rl.agents.scripted import PolicyController
from rl.envs.vec_env import DroneVecEnv
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.drone_sim import DroneSim
from rl.sim.observations import PER_CUSTOMER, SELF, TRUCK, local_size
from rl.training.imitation import (
    actor_parameters,
    clone_actor,
    freeze_actor,
    teacher_demos,
    warm_start,
)
from rl.training.teacher import TURNS_DEG, teacher_commands

OPT = EnvOptions(actions="continuous")
S = PAPER_SCENARIOS["paper-s"]


def _model(head: str = "mlp", options: EnvOptions = OPT) -> PPO:
    venv = DroneVecEnv([S, S], options, seed=0)
    kwargs = {"local_dim": local_size(options), "n_actions": 0, "actor_head": head,
              "k_customers": options.k_customers}  # fmt: skip
    return PPO(MappoPolicy, venv, n_steps=32, batch_size=64, n_epochs=2, policy_kwargs=kwargs,
               seed=0)  # fmt: skip


def test_demos_are_the_teachers_full_speed_commands() -> None:
    demos = teacher_demos([S], OPT, 600, seed=0)
    obs, act = demos.obs, demos.commands
    assert obs.shape == (len(act), local_size(OPT)) and act.shape[1] == 2 and len(act) >= 600
    norms = np.hypot(act[:, 0], act[:, 1])
    flying = norms > 0
    assert flying.mean() > 0.5 and np.allclose(norms[flying], 1.0, atol=1e-5)
    assert np.array_equal(obs, teacher_demos([S], OPT, 600, seed=0).obs)  # seeded


def test_each_label_names_the_option_whose_waypoint_direction_the_teacher_flies() -> None:
    # the command is that direction, or it turned by one of TURNS_DEG to keep clear
    demos = teacher_demos([PAPER_SCENARIOS["paper-m"]], OPT, 3000, seed=3)
    known = demos.labels >= 0
    assert known.mean() > 0.9
    base = SELF + TRUCK
    turns = []
    for x, cmd, lab in zip(demos.obs[known], demos.commands[known], demos.labels[known],
                           strict=True):  # fmt: skip
        direction = x[SELF : SELF + 2] if lab == 1 else x[base + PER_CUSTOMER * (lab - 2) + 1 :][:2]
        assert lab == 1 or x[base + PER_CUSTOMER * (lab - 2)] == 1.0  # a present slot
        if not np.any(direction):  # at the truck, going nowhere
            continue
        turn = math.degrees(math.atan2(direction[0] * cmd[1] - direction[1] * cmd[0],
                                       float(direction @ cmd)))  # fmt: skip
        assert min(abs(turn - t) for t in TURNS_DEG) < 1e-3, turn
        turns.append(turn)
    # the turn label names that turn
    for x, cmd, lab, k in zip(demos.obs[known], demos.commands[known], demos.labels[known],
                              demos.turns[known], strict=True):  # fmt: skip
        direction = x[SELF : SELF + 2] if lab == 1 else x[base + PER_CUSTOMER * (lab - 2) + 1 :][:2]
        if np.any(direction):
            a = math.radians(TURNS_DEG[k])
            turned = [math.cos(a) * direction[0] - math.sin(a) * direction[1],
                      math.sin(a) * direction[0] + math.cos(a) * direction[1]]  # fmt: skip
            np.testing.assert_allclose(cmd, turned, atol=1e-5)
    assert demos.turns.min() == 0 and demos.turns.max() > 0
    assert 0.5 < np.mean(np.abs(turns) < 1e-3) < 1.0  # mostly straight, turning sometimes


def test_cloned_actor_flies_the_demonstrated_commands() -> None:
    for head in ("mlp", "pointer", "pointer-turn"):
        pol = _model(head).policy
        assert isinstance(pol, MappoPolicy) and pol.pointer == (head != "mlp")
        demos = teacher_demos([S], OPT, 4000, seed=1)
        shared = SharedPolicy(pol, OPT)
        before = float(np.mean((shared.act(demos.obs) - demos.commands) ** 2))
        clone_actor(pol, demos, epochs=30, batch_size=256)
        after = float(np.mean((shared.act(demos.obs) - demos.commands) ** 2))
        assert after < 0.2 * before, (head, before, after)


def test_dagger_rounds_add_states_the_clone_flew_to() -> None:
    lpt = EnvOptions(assignment="lpt")
    pol = _model("pointer", lpt).policy
    assert isinstance(pol, MappoPolicy)
    one = teacher_demos([S], lpt, 500, seed=2)
    flown = teacher_demos([S], lpt, 500, seed=2, student=pol)
    assert not np.array_equal(one.obs[: len(flown)], flown.obs[: len(one)])  # other states
    assert (one + flown).obs.shape == (len(one) + len(flown), local_size(lpt))
    warm_start(pol, [S], lpt, 4000, seed=2, rounds=2)
    row = evaluate_controller(PolicyController(SharedPolicy(pol, lpt)), "paper-s", 3,
                              options=lpt)  # fmt: skip
    assert row.delivered_pct == 100.0 and row.flight_ratio < 1.05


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
        return teacher_commands(sim)


def test_teacher_delivers_everything_nearly_straight() -> None:
    row = evaluate_controller(_Teacher(), "paper-m", 3, options=OPT)
    assert row.delivered_pct == 100.0
    assert row.flight_ratio < 1.12  # the 8-direction staircase alone is 1.06; chasing: > 1.2
