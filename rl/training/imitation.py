"""Warm start by imitation: the actor first copies a teacher, then PPO trains it.

A Gaussian actor trained by PPO from scratch learns *where* to fly long before it learns to
fly there at full speed: the advantage of a faster step is only the discount and the step
cost, a small signal next to the value noise. After 3 M agent-steps on ``mixed`` its
deterministic commands still flew 1.48x (paper-s) and 1.55x (paper-m) the shortest paths,
44 % of its flying commands below 0.9 of full speed (2026-12-15, 20 episodes each).

So, when ``TrainConfig.imitation_steps`` is set, :func:`warm_start` flies the teacher of
:mod:`rl.training.teacher` (Smith's rule over the customers the drone may serve, full speed
along the shortest path, small turns to keep clear of other drones) on the training
scenarios and records ``(local observation, command, option, turn)`` of every drone that can move.
The actor then learns the teacher's option by cross-entropy and its command by MSE
(:func:`clone_actor`; a linear head regresses the command only); a ``"pointer-turn"`` head
also learns the teacher's turn by cross-entropy. Every decision of the
teacher can be read off the drone's own observation, so the copy can be exact; the scripted
controller's LPT queues under ``assignment="free"`` are a global plan the actor cannot see
(cloning them averaged between customers: 1.34x / 1.42x). Further rounds (DAgger,
``TrainConfig.imitation_rounds``) let the clone fly and the teacher label the states it
reaches. PPO then starts from the cloned actor with a small log-std (:data:`WARM_LOG_STD`);
its first ``critic_warmup`` agent-steps train the critic only (the actor is frozen), so that
the first policy updates see a value function instead of noise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch as th

from rl.agents.heads import pointer_parts
from rl.agents.policy import MappoPolicy
from rl.sim.config import EnvOptions, Scenario
from rl.sim.drone_sim import DroneSim
from rl.sim.observations import local_obs
from rl.sim.world import make_layout
from rl.training.teacher import option_labels, teacher_targets, teacher_turns

#: The Gaussian's log-std after imitation (std 0.2 of a unit command).
WARM_LOG_STD = float(np.log(0.2))
#: Cross-entropy weight of a demonstrated turn other than straight ahead. Turns are ~1 % of
#: the drone-steps, and with the MLP's turn scores alone an unweighted clone keeps straight
#: where the teacher turned; the closeness features name the turn without a weight, so the
#: shipped recipe uses 1. ``benchmarks/bench_turn_head.py`` sets 8 for its ablation row.
TURN_WEIGHT = 1.0


@dataclass(frozen=True)
class Demos:
    """Demonstrations: local observations, the teacher's commands, option and turn labels."""

    obs: np.ndarray  # (B, local_size) float32
    commands: np.ndarray  # (B, 2) float32
    labels: np.ndarray  # (B,) int64, -1 where no option flies the teacher's target
    turns: np.ndarray  # (B,) int64, the index into TURNS_DEG of the teacher's turn

    def __len__(self) -> int:
        return len(self.obs)

    def __add__(self, other: Demos) -> Demos:
        return Demos(*(np.concatenate([a, b]) for a, b in zip(self.arrays(), other.arrays(),
                                                               strict=True)))  # fmt: skip

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The four arrays in field order."""
        return self.obs, self.commands, self.labels, self.turns


def teacher_demos(
    scenarios: Sequence[Scenario],
    options: EnvOptions,
    steps: int,
    seed: int,
    student: MappoPolicy | None = None,
) -> Demos:
    """At least ``steps`` drone-steps of every drone that can move, labelled by the teacher,
    cycling over ``scenarios`` (one seeded episode each in turn).

    The teacher flies the episodes; with ``student`` the student's deterministic commands fly
    them instead and the teacher only labels the states it reaches (DAgger, Ross et al.
    2011: the states a clone's small errors lead to are the ones it must learn to recover
    from).
    """
    rng = np.random.default_rng(seed)
    obs: list[np.ndarray] = []
    act: list[np.ndarray] = []
    lab: list[np.ndarray] = []
    turns: list[np.ndarray] = []
    count, episode = 0, 0
    while count < steps:
        scenario = scenarios[episode % len(scenarios)]
        sim = DroneSim(make_layout(scenario, rng, options), options)
        while True:
            target = teacher_targets(sim)
            cmd, turn = teacher_turns(sim, target)
            a = cmd.astype(np.float32)
            movable = target >= 0
            seen = local_obs(sim)
            obs.append(seen[movable])
            act.append(a[movable])
            lab.append(option_labels(sim, target)[movable])
            turns.append(turn[movable])
            count += int(movable.sum())
            if student is not None:
                with th.no_grad():
                    x = th.as_tensor(seen, device=student.device)
                    a = np.clip(student.actor_logits(x).cpu().numpy(), -1.0, 1.0)
            _, terminated, truncated = sim.step(a)
            if terminated or truncated:
                break
        episode += 1
    return Demos(np.concatenate(obs), np.concatenate(act), np.concatenate(lab),
                 np.concatenate(turns).astype(np.int64))  # fmt: skip


def actor_parameters(policy: MappoPolicy) -> list[th.nn.Parameter]:
    """The actor's parameters: its MLP, its head and (Gaussian) the log-std."""
    std = [policy.log_std] if policy.continuous else []
    return [*_mean_parameters(policy), *std]


def _mean_parameters(policy: MappoPolicy) -> list[th.nn.Parameter]:
    """The parameters of the actor's mean: its MLP, its head and the turn features' weights."""
    mlp = policy.mlp_extractor.policy_net  # type: ignore[union-attr]
    gap = [] if policy.gap_weights is None else [policy.gap_weights]
    return [*mlp.parameters(), *policy.action_net.parameters(), *gap]


def clone_actor(
    policy: MappoPolicy,
    demos: Demos,
    epochs: int = 20,
    batch_size: int = 1024,
    learning_rate: float = 1e-3,
    seed: int = 0,
) -> float:
    """Fit the actor to ``demos``; the final epoch's mean loss.

    The Gaussian mean is regressed on the commands (MSE); a pointer head
    (:mod:`rl.agents.policy`) also learns the teacher's option by cross-entropy on its option
    scores (rows with a label). Only the actor's MLP and head are trained (the log-std and
    the critic are left).
    """
    opt = th.optim.Adam(_mean_parameters(policy), lr=learning_rate)
    x = th.as_tensor(demos.obs, device=policy.device)
    y = th.as_tensor(demos.commands, device=policy.device)
    label = th.as_tensor(demos.labels, device=policy.device)
    turn = th.as_tensor(demos.turns, device=policy.device)
    gen = th.Generator().manual_seed(seed)
    loss_sum, batches = 0.0, 0
    for _ in range(epochs):
        loss_sum, batches = 0.0, 0
        for idx in th.randperm(len(x), generator=gen).split(batch_size):
            loss = _clone_loss(policy, x[idx], y[idx], label[idx], turn[idx])
            opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            opt.step()
            loss_sum, batches = loss_sum + float(loss.detach()), batches + 1
    return loss_sum / max(batches, 1)


def _clone_loss(
    policy: MappoPolicy, x: th.Tensor, y: th.Tensor, label: th.Tensor, turn: th.Tensor
) -> th.Tensor:
    if not policy.pointer:
        return th.nn.functional.mse_loss(policy.actor_logits(x), y)
    # one forward pass gives the mean (what actor_logits returns) and the option/turn scores
    head = policy.action_net(policy.mlp_extractor.forward_actor(x))
    mean, options, turns = pointer_parts(head, x, policy.k_customers, policy.turns_deg,
                                         policy.turn_geometry, policy.gap_weights)  # fmt: skip
    loss = th.nn.functional.mse_loss(mean, y)
    known = label >= 0
    if bool(known.any()):
        loss = loss + th.nn.functional.cross_entropy(options[known], label[known])
    if turns is not None:
        weight = th.ones(turns.shape[1], device=head.device)
        weight[1:] = TURN_WEIGHT
        loss = loss + th.nn.functional.cross_entropy(turns, turn, weight=weight)
    return loss


def warm_start(
    policy: MappoPolicy,
    scenarios: Sequence[Scenario],
    options: EnvOptions,
    steps: int,
    seed: int,
    rounds: int = 1,
) -> float:
    """Clone the teacher into ``policy``'s actor; returns the final imitation loss.

    Round one clones ``steps`` drone-steps the teacher flew; each further round adds
    ``steps`` drone-steps the clone flew and the teacher labelled (DAgger) and fits the
    actor on everything gathered so far.
    """
    demos = teacher_demos(scenarios, options, steps, seed)
    loss = clone_actor(policy, demos, seed=seed)
    for r in range(1, rounds):
        demos = demos + teacher_demos(scenarios, options, steps, seed + r, student=policy)
        loss = clone_actor(policy, demos, epochs=10, seed=seed + r)
    with th.no_grad():  # explore around the copied commands, not 0.37 off them
        policy.log_std.fill_(WARM_LOG_STD)
    return loss


def freeze_actor(policy: MappoPolicy, frozen: bool) -> None:
    """Freeze (or unfreeze) the actor, so that PPO's updates train the critic only."""
    for p in actor_parameters(policy):
        p.requires_grad_(not frozen)
