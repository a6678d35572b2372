"""The shared actor, the joint-action critic and TorchRL's losses around them.

Tensordict layout of one env copy (batch ``[copies]``, or ``[batch]`` when sampled):
``("agents", "observation")`` ``(slots, obs_dim)``, ``("agents", "mask")`` ``(slots, 1)``
(drone present and active), ``("agents", "action")`` ``(slots, 2)``, and under ``"next"``
the next observation and mask, the per-drone ``reward``, ``done`` and ``terminated``
(each ``(slots, 1)``).

* :class:`ActorNet`: LayerNorm, a ReLU MLP and tanh, applied to every slot with the same
  weights (parameter sharing), so it flies any number of drones; absent slots act 0.
* :class:`JointCritic`: ``Q_i(o_1..o_N, a_1..a_N)`` for every drone ``i`` of a copy, from its
  own observation and action plus every present drone's observation and action (absent
  and finished drones zeroed). Hand-written: TorchRL's ``MultiAgentMLP(centralised=True,
  share_params=True)`` gives every agent the same output (a team Q), while the rewards here
  are per drone and the critic must say whose value it is; the joint part's first layer is
  computed once per copy rather than once per drone, and the per-drone layers run on the
  active slots only (``TD3Loss(deactivate_vmap=True)``: the twin critics are evaluated one
  after the other, as ``torch.vmap`` cannot batch data-dependent shapes).
* :func:`make_loss`: ``TD3Loss`` (MATD3: twin critics, min of the two targets, target
  policy smoothing) or ``DDPGLoss`` (MADDPG), both with target actor and critic, TD(0)
  targets, and TorchRL's loss mask so padded and finished slots carry no loss.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import MLP, AdditiveGaussianModule
from torchrl.objectives import DDPGLoss, LossModule, SoftUpdate, TD3Loss, ValueEstimators

from rl.offpolicy.config import OffPolicyConfig

OBS = ("agents", "observation")
MASK = ("agents", "mask")
ACTION = ("agents", "action")
Q_VALUE = ("agents", "state_action_value")
REWARD = ("agents", "reward")
DONE = ("agents", "done")
TERMINATED = ("agents", "terminated")
#: Continuous velocity command per drone.
ACTION_DIM = 2


class ActorNet(nn.Module):
    """Deterministic shared actor: ``tanh(MLP(LayerNorm(o_i)))`` in ``[-1, 1]^2`` per slot."""

    def __init__(self, obs_dim: int, hidden: int) -> None:
        super().__init__()
        self.obs_dim, self.hidden = obs_dim, hidden
        self.norm = nn.LayerNorm(obs_dim)
        self.mlp = MLP(in_features=obs_dim, out_features=ACTION_DIM, num_cells=[hidden, hidden],
                       activation_class=nn.ReLU)  # fmt: skip

    def forward(self, obs: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """Actions ``(..., slots, 2)``; zero where ``mask`` ``(..., slots, 1)`` is False."""
        act = torch.tanh(self.mlp(self.norm(obs)))
        if mask is not None:
            act = torch.where(mask, act, torch.zeros_like(act))
        return act


class JointCritic(nn.Module):
    """Per-drone Q from the own (observation, action) and every drone's (observation, action).

    ``h_i = relu(W_own [o_i, a_i] + W_joint [o_1, a_1, ..., o_N, a_N] + b)``, then an MLP to
    one value per drone. Absent and finished drones enter as zeros.
    """

    def __init__(self, obs_dim: int, n_slots: int, hidden: int) -> None:
        super().__init__()
        per = obs_dim + ACTION_DIM
        self.norm = nn.LayerNorm(obs_dim)
        self.own = nn.Linear(per, hidden)
        self.joint = nn.Linear(n_slots * per, hidden, bias=False)
        self.head = MLP(in_features=hidden, out_features=1, num_cells=[hidden],
                        activation_class=nn.ReLU)  # fmt: skip

    def forward(self, obs: torch.Tensor, action: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """``(..., slots, 1)`` values of ``obs`` ``(..., slots, obs_dim)`` and ``action``.

        Only the active slots go through the per-drone layers (a mixed run pads copies of
        4 drones to 15 slots); the others get the value 0, which the loss mask drops.
        """
        x = torch.cat([self.norm(obs), action], dim=-1)
        x = torch.where(mask, x, torch.zeros_like(x))
        joint = self.joint(x.flatten(-2)).unsqueeze(-2).expand(*x.shape[:-1], -1)
        active = mask.squeeze(-1)
        q = x.new_zeros(*x.shape[:-1], 1)
        q[active] = self.head(torch.relu(self.own(x[active]) + joint[active]))
        return q


@dataclass
class Learner:
    """The modules of one run: actor, exploration policy, loss (with its critics) and targets."""

    actor: TensorDictModule
    explore: TensorDictSequential
    noise: AdditiveGaussianModule
    loss: LossModule
    updater: SoftUpdate
    actor_params: list[nn.Parameter]
    critic_params: list[nn.Parameter]


def make_learner(
    cfg: OffPolicyConfig, obs_dim: int, n_slots: int, noise_steps: int, device: torch.device
) -> Learner:
    """Build the actor, critic(s), loss, soft target updater and exploration noise.

    ``noise_steps`` is the number of vector steps over which the exploration noise anneals
    from ``noise_init`` to ``noise_end``.
    """
    actor = TensorDictModule(ActorNet(obs_dim, cfg.hidden), in_keys=[OBS, MASK],
                             out_keys=[ACTION])  # fmt: skip
    critic = TensorDictModule(JointCritic(obs_dim, n_slots, cfg.critic_hidden),
                              in_keys=[OBS, ACTION, MASK], out_keys=[Q_VALUE])  # fmt: skip
    loss: LossModule
    if cfg.algo == "matd3":
        loss = TD3Loss(actor, critic, bounds=(-1.0, 1.0), num_qvalue_nets=2,
                       policy_noise=cfg.policy_noise, noise_clip=cfg.noise_clip,
                       loss_function="l2", deactivate_vmap=True)  # fmt: skip
        loss.set_keys(action=ACTION, state_action_value=Q_VALUE, reward=REWARD, done=DONE,
                      terminated=TERMINATED)  # fmt: skip
        critic_params = list(loss.qvalue_network_params.values(True, True))
    else:
        loss = DDPGLoss(actor, critic, loss_function="l2", delay_actor=True, delay_value=True)
        loss.set_keys(state_action_value=Q_VALUE, reward=REWARD, done=DONE,
                      terminated=TERMINATED)  # fmt: skip
        critic_params = list(loss.value_network_params.values(True, True))
    loss.loss_mask_key = MASK
    loss.make_value_estimator(ValueEstimators.TD0, gamma=cfg.gamma)
    loss.to(device)
    spec = Bounded(-1.0, 1.0, shape=(n_slots, ACTION_DIM), device=device)
    noise = AdditiveGaussianModule(spec, sigma_init=float(cfg.noise_init),
                                   sigma_end=float(cfg.noise_end),
                                   annealing_num_steps=max(1, noise_steps), action_key=ACTION,
                                   device=device)  # fmt: skip
    explore = TensorDictSequential(actor, noise)
    actor_params = list(loss.actor_network_params.values(True, True))
    return Learner(actor, explore, noise, loss, SoftUpdate(loss, tau=cfg.tau), actor_params,
                   critic_params)  # fmt: skip
