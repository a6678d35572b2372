"""Warm start by imitation: the actor first copies a teacher, then PPO trains it.

A Gaussian actor trained by PPO from scratch learns *where* to fly long before it learns to
fly there at full speed: the advantage of a faster step is only the discount and the step
cost, a small signal next to the value noise. After 3 M agent-steps on ``mixed`` its
deterministic commands still flew 1.48x (paper-s) and 1.55x (paper-m) the shortest paths,
44 % of its flying commands below 0.9 of full speed (2026-12-15, 20 episodes each).

So, when ``TrainConfig.imitation_steps`` is set, :func:`warm_start` flies a teacher
(:func:`nearest_commands`: full speed along the geodesic waypoint direction to the nearest
open customer no other parcel-carrying drone is closer to, else home) on the training
scenarios, records ``(local observation, command)`` of every drone that can move, and
regresses the actor's Gaussian mean on the commands (behaviour cloning, MSE). Its target
is readable from the drone's own observation, so the copy can be exact; the scripted
controller's LPT queues are a global plan the actor cannot see (cloning them averaged
between customers: 1.34x / 1.42x). PPO then starts from the cloned actor with a small
log-std (:data:`WARM_LOG_STD`); its first ``critic_warmup`` agent-steps train the critic
only (the actor is frozen), so that the first policy updates see a value function instead
of noise. The teacher alone, 10 episodes each, flew 1.025x / 1.067x / 1.054x on
paper-s/m/l with 0.1 / 0.9 / 4.0 collisions per episode.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch as th

from rl.agents.policy import MappoPolicy
from rl.sim.config import EnvOptions, Scenario
from rl.sim.drone_sim import FLYING, READY, DroneSim
from rl.sim.observations import local_obs
from rl.sim.world import make_layout

#: The Gaussian's log-std after imitation (std 0.2 of a unit command).
WARM_LOG_STD = float(np.log(0.2))


def nearest_commands(sim: DroneSim) -> np.ndarray:
    """The teacher's ``(n, 2)`` commands: full speed along the geodesic waypoint direction to
    the nearest open customer it may serve while carrying a parcel, else to the truck.

    Unlike the scripted controller's LPT queues, this target can be read off the drone's own
    observation (its nearest open customers and the truck, each with its waypoint direction),
    so the actor can copy it exactly instead of averaging between customers it cannot tell
    apart (regressing on the LPT targets left the clone flying 1.3-1.4x the shortest paths).
    """
    c = sim.c
    cmd = np.zeros((sim.n, 2))
    movable = (sim.status == READY) | (sim.status == FLYING)
    open_ = sim.layout.allowed & ~sim.served[None, :]
    rivals = movable & sim.carrying  # drones with a parcel that could take a customer
    for i in np.nonzero(movable)[0]:
        target = c
        if sim.carrying[i] and open_[i].any():
            dist = np.where(open_[i], sim.G[i, :c], np.inf)
            others = np.delete(np.nonzero(rivals)[0], np.nonzero(np.nonzero(rivals)[0] == i)[0])
            # a customer another parcel-carrying drone is closer to is left to that drone
            taken = (sim.G[others, :c] < dist[None, :]).any(axis=0) if len(others) else False
            free = np.where(taken, np.inf, dist)
            target = int(np.argmin(free if np.isfinite(free).any() else dist))
        cmd[i] = sim.W[i, target]
    return cmd


def teacher_demos(
    scenarios: Sequence[Scenario], options: EnvOptions, steps: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(obs, commands)`` of at least ``steps`` drone-steps flown by the teacher
    (:func:`nearest_commands`), cycling over ``scenarios`` (one seeded episode each in turn)."""
    rng = np.random.default_rng(seed)
    obs: list[np.ndarray] = []
    act: list[np.ndarray] = []
    count, episode = 0, 0
    while count < steps:
        scenario = scenarios[episode % len(scenarios)]
        sim = DroneSim(make_layout(scenario, rng, options), options)
        while True:
            a = nearest_commands(sim).astype(np.float32)
            movable = (sim.status == READY) | (sim.status == FLYING)
            obs.append(local_obs(sim)[movable])
            act.append(a[movable])
            count += int(movable.sum())
            _, terminated, truncated = sim.step(a)
            if terminated or truncated:
                break
        episode += 1
    return np.concatenate(obs), np.concatenate(act)


def actor_parameters(policy: MappoPolicy) -> list[th.nn.Parameter]:
    """The actor's parameters: its MLP, its head and (Gaussian) the log-std."""
    mlp = policy.mlp_extractor.policy_net  # type: ignore[union-attr]
    std = [policy.log_std] if policy.continuous else []
    return [*mlp.parameters(), *policy.action_net.parameters(), *std]


def clone_actor(
    policy: MappoPolicy,
    obs: np.ndarray,
    commands: np.ndarray,
    epochs: int = 20,
    batch_size: int = 1024,
    learning_rate: float = 1e-3,
    seed: int = 0,
) -> float:
    """Regress the actor's Gaussian mean on ``commands`` (MSE); the final epoch's mean loss.

    Only the actor's MLP and mean head are trained (the log-std and the critic are left).
    """
    mlp = policy.mlp_extractor.policy_net  # type: ignore[union-attr]
    params = [*mlp.parameters(), *policy.action_net.parameters()]
    opt = th.optim.Adam(params, lr=learning_rate)
    x = th.as_tensor(obs, device=policy.device)
    y = th.as_tensor(commands, device=policy.device)
    gen = th.Generator().manual_seed(seed)
    loss_sum, batches = 0.0, 0
    for _ in range(epochs):
        loss_sum, batches = 0.0, 0
        for idx in th.randperm(len(x), generator=gen).split(batch_size):
            loss = th.nn.functional.mse_loss(policy.actor_logits(x[idx]), y[idx])
            opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            opt.step()
            loss_sum, batches = loss_sum + float(loss.detach()), batches + 1
    return loss_sum / max(batches, 1)


def warm_start(
    policy: MappoPolicy, scenarios: Sequence[Scenario], options: EnvOptions, steps: int, seed: int
) -> float:
    """Clone the scripted controller into ``policy``'s actor from ``steps`` demo drone-steps;
    returns the final imitation loss."""
    obs, commands = teacher_demos(scenarios, options, steps, seed)
    loss = clone_actor(policy, obs, commands, seed=seed)
    with th.no_grad():  # explore around the copied commands, not 0.37 off them
        policy.log_std.fill_(WARM_LOG_STD)
    return loss


def freeze_actor(policy: MappoPolicy, frozen: bool) -> None:
    """Freeze (or unfreeze) the actor, so that PPO's updates train the critic only."""
    for p in actor_parameters(policy):
        p.requires_grad_(not frozen)
