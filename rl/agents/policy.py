"""The shared actor-critic (MAPPO-style centralised critic) and the inference wrapper.

Slot observations are ``[local | global]``. :class:`MappoPolicy` gives the actor a feature
extractor that keeps only the local part, and the critic one that keeps ``[local | global]``
(``critic="central"``) or only the local part (``critic="local"``, IPPO). Both inputs go
through a LayerNorm.

The action space decides the actor's head (SB3's choice of distribution):

* ``Discrete`` (the compass action sets): categorical logits; the last ``n_actions`` local
  entries are the action mask, applied to the logits when ``use_mask`` is set.
* ``Box(-1, 1, (2,))`` (continuous velocity commands): SB3's diagonal Gaussian with a
  state-independent log-std (``log_std_init``). Actions are **clipped**, not squashed: PPO
  stores the unclipped sample (so its log-probability is exact) and SB3 clips what it sends
  to the env to the Box; the deterministic action is the mean clipped to ``[-1, 1]``. A tanh
  squash would bias the log-probabilities unless corrected and saturates the mean, where a
  clip leaves the mean's direction exact inside the box, which is what flies straight.

The Gaussian's mean comes from one of three heads (``actor_head``; :mod:`rl.agents.heads`):

* ``"pointer"``: the head scores ``2 + K`` options -- hover, the truck, each of the ``K``
  customer slots of the observation (absent slots masked, and every slot while the drone
  carries no parcel) -- and the heading is the softmax-weighted sum of their **waypoint
  directions** (hover: zero; the others: the unit direction of the first waypoint of the
  obstacle-aware shortest path, which the observation carries), plus a learned residual
  velocity of two more outputs; the mean flies that heading at full speed times the weight
  not on hover. A confident policy therefore flies the exact shortest path at full speed. A
  plain linear head has to reproduce a unit vector picked out of its input by regression,
  and never does it exactly: the mean comes out short or bent (MAPPO from scratch flew
  1.48x the shortest paths; with imitation 1.11-1.18x). This is the attention over
  candidate targets of pointer networks (Vinyals et al. 2015), on the observation's slots.
* ``"pointer-turn"`` (the default of :class:`rl.training.train.TrainConfig`): the same, and
  the heading is turned by a softmax over the teacher's turns
  (:data:`rl.agents.numpy_actor.POINTER_TURNS_DEG`), each scored by the MLP plus learned
  weights on how close that turned step comes to the observed neighbours
  (:mod:`rl.agents.turns`; the geometry, ``turn_geometry``, is saved with the policy).
  With the residual alone, a clone of the teacher collided 7-8 times in 100 paper-m
  episodes where the teacher collided once.
* ``"mlp"``: a linear layer on the actor's latent (SB3's head; the discrete actors and the
  earlier shipped continuous policies).

On the CPU the pointer heads run as compiled kernels with a hand-written backward pass
(:mod:`rl.agents.head_kernel`; the torch functions of :mod:`rl.agents.heads` define them and
run elsewhere): their ~90 small tensor operations cost more than the actor's MLP did.
"""

from __future__ import annotations

from concurrent.futures import Executor
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs
from torch import nn
from torch.nn import functional as F

from rl.agents.files import policy_path, read_sidecar, sidecar_options
from rl.agents.head_kernel import pointer_mean_compiled
from rl.agents.heads import head_size
from rl.agents.norm_linear import norm_linear
from rl.agents.numpy_actor import POINTER_TURNS_DEG, categorical_action, gaussian_action
from rl.agents.turns import TURN_FEATURES, TurnGeometry
from rl.sim.config import EnvOptions

_NEG = -1e8
#: Initial log-std of the Gaussian head (continuous actions).
LOG_STD_INIT = -1.0
#: The actor heads of continuous policies (see the module docstring).
ACTOR_HEADS = ("pointer-turn", "pointer", "mlp")


class SliceExtractor(BaseFeaturesExtractor):
    """Keeps ``obs[:, start:stop]``."""

    def __init__(self, observation_space: spaces.Box, start: int, stop: int) -> None:
        super().__init__(observation_space, stop - start)
        self.start, self.stop = start, stop

    def forward(self, observations: th.Tensor) -> th.Tensor:
        """Network forward pass (see the class docstring)."""
        return observations[:, self.start : self.stop]


class TanhMLP(nn.Sequential):
    """LayerNorm, then two tanh layers (``Sequential`` indices 0-4, as the saved policies
    name them). The forward pass calls the functional operations on the layers' weights: the
    same operations and bits as running the six modules, without five module calls (a tenth
    of a 32-row rollout forward pass).

    With :attr:`backward_helper` set (PPO's update, :mod:`rl.training.ppo`), the first
    layer's weight gradient is computed on that executor's thread
    (:func:`rl.agents.norm_linear.norm_linear`; same bits).
    """

    #: An executor for the first layer's weight gradient (None: autograd's own pass).
    backward_helper: Executor | None = None

    def __init__(self, n_in: int, hidden: int) -> None:
        super().__init__(nn.LayerNorm(n_in), nn.Linear(n_in, hidden), nn.Tanh(),
                         nn.Linear(hidden, hidden), nn.Tanh())  # fmt: skip

    def forward(self, x: th.Tensor) -> th.Tensor:
        """Network forward pass (see the class docstring)."""
        norm, first, second = (
            cast(nn.LayerNorm, self[0]),
            cast(nn.Linear, self[1]),
            cast(nn.Linear, self[3]),
        )
        x = th.tanh(norm_linear(x, norm, first, self.backward_helper))
        return th.tanh(F.linear(x, second.weight, second.bias))


class ActorCriticNets(nn.Module):
    """Separate actor and critic MLPs on inputs of different sizes."""

    def __init__(self, actor_in: int, critic_in: int, hidden: int, critic_hidden: int) -> None:
        super().__init__()
        self.policy_net = TanhMLP(actor_in, hidden)
        self.value_net = TanhMLP(critic_in, critic_hidden)
        self.latent_dim_pi = hidden
        self.latent_dim_vf = critic_hidden

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Network forward pass (see the class docstring)."""
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        """Actor latent from the actor's features."""
        return self.policy_net(features)

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        """Critic latent from the critic's features."""
        return self.value_net(features)


class MappoPolicy(ActorCriticPolicy):
    """Actor on the local observation; critic on the global state (or local, for IPPO).

    Extra keyword arguments: ``local_dim`` (length of the local part), ``n_actions`` (length
    of the action mask at the end of the local part; 0 for continuous actions), ``critic``
    (``"central"`` or ``"local"``), ``use_mask`` (discrete only), ``hidden``,
    ``critic_hidden``, ``actor_head`` (``"mlp"``, ``"pointer"`` or ``"pointer-turn"``,
    continuous only), ``turns_deg`` (default: the head's), ``turn_geometry``
    (``"pointer-turn"``: :meth:`rl.agents.turns.TurnGeometry.as_tuple`) and
    ``k_customers`` (the observation's customer slots, read by the pointer head). SB3's
    ``log_std_init`` defaults to :data:`LOG_STD_INIT`.
    """

    def __init__(
        self,
        *args: Any,
        local_dim: int,
        n_actions: int,
        critic: str = "central",
        use_mask: bool = True,
        hidden: int = 64,
        critic_hidden: int = 128,
        actor_head: str = "mlp",
        k_customers: int = 0,
        turns_deg: tuple[float, ...] | None = None,
        turn_geometry: tuple[float, float, float, float] | None = None,
        **kwargs: Any,
    ) -> None:
        if actor_head not in ACTOR_HEADS:
            raise ValueError(f"actor_head must be one of {ACTOR_HEADS}, not {actor_head!r}")
        self.actor_head = actor_head
        if turns_deg is None:
            turns_deg = POINTER_TURNS_DEG if actor_head == "pointer-turn" else ()
        #: The turns the head scores (saved with the policy, so a later change of the
        #: default turns does not change a trained policy).
        self.turns_deg = tuple(float(t) for t in turns_deg)
        #: The turn features' geometry (``"pointer-turn"`` only; None: turns from the MLP).
        self.turn_geometry = None
        if turn_geometry is not None and self.turns_deg:
            self.turn_geometry = TurnGeometry.from_tuple(turn_geometry)
        self.gap_weights: nn.Parameter | None = None
        self.k_customers = k_customers
        self.local_dim = local_dim
        self.n_actions = n_actions
        self.critic = critic
        self.use_mask = use_mask
        self.hidden = hidden
        self.critic_hidden = critic_hidden
        kwargs["share_features_extractor"] = False
        # std 0.37 for a [-1, 1] command (SB3's default 1.0 mostly hits the clip); unused
        # by the discrete head
        kwargs.setdefault("log_std_init", LOG_STD_INIT)
        super().__init__(*args, **kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            local_dim=self.local_dim,
            n_actions=self.n_actions,
            critic=self.critic,
            use_mask=self.use_mask,
            hidden=self.hidden,
            critic_hidden=self.critic_hidden,
            actor_head=self.actor_head,
            k_customers=self.k_customers,
            turns_deg=self.turns_deg,
            turn_geometry=None if self.turn_geometry is None else self.turn_geometry.as_tuple(),
        )
        return data

    def _build(self, lr_schedule: Any) -> None:
        full = int(self.observation_space.shape[0])  # type: ignore[index]
        box = self.observation_space
        assert isinstance(box, spaces.Box)
        self.pi_features_extractor = SliceExtractor(box, 0, self.local_dim)
        stop = full if self.critic == "central" else self.local_dim
        self.vf_features_extractor = SliceExtractor(box, 0, stop)
        self.features_extractor = self.pi_features_extractor
        super()._build(lr_schedule)
        if self.pointer:
            # 2 + K option scores, the turn scores and a 2-d residual; small weights:
            # near-uniform scores and a zero residual to start from (SB3's gain for its own
            # action head)
            size = head_size(self.k_customers, self.turns_deg)
            self.action_net = nn.Linear(self.hidden, size)
            nn.init.orthogonal_(self.action_net.weight, gain=0.01)
            nn.init.zeros_(self.action_net.bias)
            if self.turn_geometry is not None:  # the turn features start unweighted
                self.gap_weights = nn.Parameter(th.zeros(TURN_FEATURES))
            # the optimizer SB3 just built holds the replaced head's parameters
            self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
                self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
            )

    def _build_mlp_extractor(self) -> None:
        critic_in = self.vf_features_extractor.features_dim
        self.mlp_extractor = ActorCriticNets(  # type: ignore[assignment]
            self.local_dim, critic_in, self.hidden, self.critic_hidden
        )

    @property
    def continuous(self) -> bool:
        """Whether the actions are continuous (a Gaussian head) rather than discrete."""
        return isinstance(self.action_space, spaces.Box)

    @property
    def pointer(self) -> bool:
        """Whether the Gaussian mean comes from the pointer head (see the module docstring)."""
        return self.actor_head in ("pointer", "pointer-turn") and self.continuous

    def _head(self, latent_pi: th.Tensor, obs: th.Tensor) -> th.Tensor:
        """Gaussian means (continuous) or masked logits (discrete) of the actor's latent."""
        out = self.action_net(latent_pi)
        if self.pointer:
            return pointer_mean_compiled(out, obs, self.k_customers, self.turns_deg,
                                         self.turn_geometry, self.gap_weights)  # fmt: skip
        if self.use_mask and not self.continuous:
            mask = obs[:, self.local_dim - self.n_actions : self.local_dim] > 0.5
            out = th.where(mask, out, th.full_like(out, _NEG))
        return out

    def _masked_dist(self, latent_pi: th.Tensor, obs: th.Tensor) -> Distribution:
        head = self._head(latent_pi, obs)
        if self.continuous:
            return self.action_dist.proba_distribution(head, self.log_std)  # type: ignore[call-arg]
        return self.action_dist.proba_distribution(action_logits=head)  # type: ignore[call-arg]

    def forward(
        self, obs: th.Tensor, deterministic: bool = False
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Actions, values and log-probabilities of ``obs`` (PPO's rollout step).

        SB3 calls this under ``no_grad``, and its results go to numpy; inference mode then
        also skips autograd's version counters and view tracking (a tenth of a 32-row pass).
        """
        with th.inference_mode(not th.is_grad_enabled()):
            actions, log_prob = self.sample_actions(obs, deterministic)
            return actions, self.predict_values(obs), log_prob

    def sample_actions(
        self, obs: th.Tensor, deterministic: bool = False
    ) -> tuple[th.Tensor, th.Tensor]:
        """Actions and their log-probabilities, without the critic: PPO's rollout step when
        the values are computed once per rollout (:mod:`rl.training.ppo`), and the actor
        part of :meth:`forward` (the critic draws no random numbers, so both give the same
        actions from the same random stream)."""
        with th.inference_mode(not th.is_grad_enabled()):
            dist = self.get_distribution(obs)
            actions = dist.get_actions(deterministic=deterministic)
            return actions, dist.log_prob(actions)

    def evaluate_actions(
        self, obs: PyTorchObs, actions: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
        """Values, log-probabilities and entropy with the action mask applied."""
        log_prob, entropy = self.actor_log_prob(obs, actions)
        return self.predict_values(obs), log_prob, entropy

    def actor_log_prob(
        self, obs: PyTorchObs, actions: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor | None]:
        """:meth:`evaluate_actions` without the critic: log-probabilities and entropy."""
        dist = self.get_distribution(obs)
        return dist.log_prob(actions), dist.entropy()

    def get_distribution(self, obs: PyTorchObs) -> Distribution:
        """The masked action distribution from the local part only."""
        assert isinstance(obs, th.Tensor)
        obs = obs.float()
        latent_pi = self.mlp_extractor.forward_actor(self.pi_features_extractor(obs))
        return self._masked_dist(latent_pi, obs)

    def predict_values(self, obs: PyTorchObs) -> th.Tensor:
        """Critic values of slot observations."""
        assert isinstance(obs, th.Tensor)
        latent_vf = self.mlp_extractor.forward_critic(self.vf_features_extractor(obs.float()))
        return self.value_net(latent_vf)

    def actor_logits(self, local_obs: th.Tensor) -> th.Tensor:
        """The actor's head from local observations only (``(B, local_dim)``): masked logits
        (discrete) or the Gaussian means, unclipped (continuous)."""
        x = local_obs[:, : self.local_dim]
        return self._head(self.mlp_extractor.forward_actor(x), x)


class SharedPolicy:
    """A trained shared policy for inference: ``act(obs_batch) -> actions``.

    ``obs_batch`` is ``(B, local_dim)`` (one row per drone, any number of drones) or the
    training layout ``(B, local_dim + global_dim)``; only the local part is read.
    """

    def __init__(
        self, policy: MappoPolicy, options: EnvOptions, meta: dict[str, Any] | None = None
    ) -> None:
        self.policy = policy.eval()
        self.options = options
        self.meta = meta or {}
        self.local_dim = policy.local_dim
        self._rng = np.random.default_rng(0)

    def seed(self, seed: int) -> None:
        """Seed the sampler used by ``act(..., deterministic=False)``."""
        self._rng = np.random.default_rng(seed)

    def act(self, obs_batch: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """One action per row of ``obs_batch``.

        Discrete: the arg-max, or sampled from the masked softmax. Continuous: the
        Gaussian mean, or a sample of it, clipped to ``[-1, 1]`` (``(B, 2)`` float32).
        """
        rows = np.asarray(obs_batch, dtype=np.float32).reshape(len(obs_batch), -1)
        obs = th.as_tensor(rows, device=self.policy.device)
        with th.no_grad():
            head = self.policy.actor_logits(obs).cpu().numpy()
        if self.policy.continuous:
            std = th.exp(self.policy.log_std).detach().cpu().numpy()
            return gaussian_action(head, std, None if deterministic else self._rng)
        return categorical_action(head, None if deterministic else self._rng)


def load_policy(path: str | Path | None = None) -> SharedPolicy:
    """Load a policy saved by :func:`rl.training.train.train` (``.zip`` with a ``.json`` sidecar).

    With ``path=None`` the default shipped policy (``rl/policies/mixed.zip``, continuous
    MAPPO; else the 8-direction ``mixed-8dir.zip``) is loaded.

    Raises
    ------
    planner.model.errors.InputError
        When the file does not exist.
    """
    from stable_baselines3 import PPO

    th.set_num_threads(1)
    p = policy_path(path)
    # The zip names the policy class by its module path at training time; pass it
    # directly so that a moved module does not break loading the shipped files.
    model = PPO.load(str(p), device="cpu", custom_objects={"policy_class": MappoPolicy})
    meta = read_sidecar(p)
    options = sidecar_options(meta)
    assert isinstance(model.policy, MappoPolicy)
    return SharedPolicy(model.policy, options, meta)
