"""SB3's PPO on two threads, with the same results: :class:`SharedPPO`.

Two changes of schedule, none of arithmetic; together the default run on the 2-core CPU
trains 1.2-1.3x as fast when its second core is free (docs/rl.md section 7):

* **The rollout's values once per rollout.** SB3's ``collect_rollouts`` runs the actor *and*
  the critic at every environment step on the step's few rows (32 on paper-s), although
  acting needs only the actor; the values are read when the rollout is complete. Here each
  step runs the actor alone (:meth:`rl.agents.policy.MappoPolicy.sample_actions`), and a
  helper thread runs the critic on the finished steps, 32 steps' rows in one pass, and on
  the terminal observations of time-limit ends (their bootstrap), while the rollout goes on
  (:class:`_DeferredValues`).
* **The update's two passes side by side.** The actor's and the critic's parameters are
  disjoint (``share_features_extractor=False``), so the gradient of PPO's loss is the
  actor's loss's gradient plus the critic's. With ``update_threads == 1`` (the default) each
  minibatch runs the critic's forward and backward pass on a worker thread while the
  calling thread runs the actor's, each on one torch thread, and the critic's first layer
  computes its weight's gradient on a third
  (:func:`rl.agents.norm_linear.norm_linear`). Then SB3's clipping and Adam step. With more
  threads, or on a GPU, the passes run one after the other (the products on
  ``update_threads`` CPU threads). The next minibatch is drawn while the critic's pass
  runs.

What stays as in SB3: the random stream, every loss and its log, the target-KL stop, the
terminal-value bootstrap of time-limit ends (one row at a time, as SB3 does; a one-row
product has other bits). ``tests/rl/training/test_ppo.py`` holds the update to SB3's
``PPO.train`` parameter for parameter, bit for bit, and the rollout to SB3's loop. The
batched values are SB3's bits wherever MKL gives a row the same bits in a 1,024-row product
as in a 32-row one, which it does on the 2-core test machine (trainings of every head and
critic give the same ``policy.pth`` bytes as SB3's loop there); the value layer (128 -> 1, a
matrix-vector product, whose bits depend on the number of rows) still runs step by step.
"""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.type_aliases import RolloutBufferSamples
from stable_baselines3.common.utils import explained_variance, obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv
from torch.nn import functional as F

from rl.agents.policy import MappoPolicy, TanhMLP

#: Rows a step from which the hidden layers' products give the same bits on all rows at once.
_BATCHED_ROWS = 4
#: Steps of a rollout whose critic values the helper thread computes in one pass.
_CHUNK_STEPS = 32


class SharedPPO(PPO):
    """PPO for :class:`~rl.agents.policy.MappoPolicy`: the rollout's values on a helper
    thread, the update's actor and critic passes side by side (one torch thread each), or
    one after the other on ``update_threads`` threads; see the module docstring."""

    #: torch threads of :meth:`train` (set after construction or loading; not saved).
    update_threads: int = 1

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """SB3's loop (``OnPolicyAlgorithm.collect_rollouts``) with the critic deferred;
        see the module docstring."""
        policy = self.policy
        assert isinstance(policy, MappoPolicy) and not self.use_sde
        assert self._last_obs is not None, "No previous observation was provided"
        policy.set_training_mode(False)
        n_steps = 0
        rollout_buffer.reset()
        callback.on_rollout_start()
        box = isinstance(self.action_space, spaces.Box)
        if box:  # the Gaussian's samples are clipped to the box, as SB3 does
            low, high = self.action_space.low, self.action_space.high  # type: ignore[attr-defined]
        placeholder = th.zeros(env.num_envs)  # the values, filled in at the end
        with _one_thread() as pool:
            critic = _DeferredValues(policy, rollout_buffer.observations, pool)
            while n_steps < n_rollout_steps:
                with th.no_grad():
                    obs_tensor = obs_as_tensor(self._last_obs, self.device)  # type: ignore[arg-type]
                    assert isinstance(obs_tensor, th.Tensor)
                    actions_t, log_probs = policy.sample_actions(obs_tensor)
                actions = actions_t.cpu().numpy()
                clipped = np.clip(actions, low, high) if box else actions
                new_obs, rewards, dones, infos = env.step(clipped)
                self.num_timesteps += env.num_envs
                callback.update_locals(locals())
                if not callback.on_step():
                    return False
                self._update_info_buffer(infos, dones)
                n_steps += 1
                if not box:
                    actions = actions.reshape(-1, 1)
                critic.time_limit_ends(n_steps - 1, dones, infos)
                rollout_buffer.add(self._last_obs, actions, rewards,  # type: ignore[arg-type]
                                   self._last_episode_starts, placeholder,  # type: ignore[arg-type]
                                   log_probs)  # fmt: skip
                critic.filled(n_steps)
                self._last_obs = new_obs  # type: ignore[assignment]
                self._last_episode_starts = dones
            rollout_buffer.values[:] = critic.values(n_steps)
            critic.bootstrap(rollout_buffer.rewards, self.gamma)
        with th.no_grad():
            values = policy.predict_values(obs_as_tensor(new_obs, self.device))  # type: ignore[arg-type]
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def train(self) -> None:
        """PPO's update: SB3's ``PPO.train``, with the actor's and the critic's passes side by
        side when :attr:`update_threads` is 1 (see the module docstring)."""
        th.set_num_threads(self.update_threads)
        try:
            # more threads: the products share them, one pass at a time; a GPU runs the
            # passes' kernels one after the other anyway
            if self.update_threads > 1 or self.device.type != "cpu":
                self._update(None)
                return
            critic = self.policy.mlp_extractor.value_net  # type: ignore[union-attr]
            assert isinstance(critic, TanhMLP)
            with _one_thread() as pool, _one_thread() as helper:
                critic.backward_helper = helper
                try:
                    self._update(pool)
                finally:
                    critic.backward_helper = None
        finally:
            th.set_num_threads(1)

    def _update(self, pool: ThreadPoolExecutor | None) -> None:
        """``n_epochs`` passes over the rollout buffer in minibatches, and SB3's log."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        progress = self._current_progress_remaining
        clip_range = float(self.clip_range(progress))  # type: ignore[operator]
        clip_vf = None if self.clip_range_vf is None else float(self.clip_range_vf(progress))  # type: ignore[operator]
        log: dict[str, list[float]] = {k: [] for k in _LOSS_KEYS}
        last: _Losses | None = None
        for _ in range(self.n_epochs):
            log["approx_kl"] = []
            stopped = False
            batches = self.rollout_buffer.get(self.batch_size)
            data = next(batches, None)
            while data is not None:
                step, data = self._minibatch(data, batches, clip_range, clip_vf, pool)
                for key in _LOSS_KEYS:
                    log[key].append(getattr(step, key))
                last = step
                if step.stopped:
                    stopped = True
                    break
            self._n_updates += 1
            if stopped:
                break
        assert last is not None
        self._record(log, last, clip_range, clip_vf)

    def _minibatch(
        self, data: RolloutBufferSamples, batches: Iterator[RolloutBufferSamples],
        clip_range: float, clip_vf: float | None, pool: ThreadPoolExecutor | None,
    ) -> tuple[_Losses, RolloutBufferSamples | None]:  # fmt: skip
        """One minibatch: the losses of SB3's ``PPO.train`` and, unless the KL limit stops
        the update, its gradient step; and the next minibatch of ``batches`` (drawn while
        the critic's pass runs). The actor's and the critic's parameters are disjoint, so
        the two losses' backward passes give the gradients of their sum."""
        policy = self.policy
        assert isinstance(policy, MappoPolicy)
        actions = data.actions
        if isinstance(self.action_space, spaces.Discrete):
            actions = data.actions.long().flatten()
        policy.optimizer.zero_grad()
        critic = pool.submit(self._value_loss, data, clip_vf) if pool is not None else None
        log_prob, entropy = policy.actor_log_prob(data.observations, actions)
        advantages = data.advantages
        if self.normalize_advantage and len(advantages) > 1:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        ratio = th.exp(log_prob - data.old_log_prob)
        policy_loss_1 = advantages * ratio
        policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
        policy_loss = -th.min(policy_loss_1, policy_loss_2).mean()
        clip_fraction = th.mean((th.abs(ratio - 1) > clip_range).float()).item()
        entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
        with th.no_grad():
            log_ratio = log_prob - data.old_log_prob
            approx_kl = float(th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy())
        stopped = self.target_kl is not None and approx_kl > 1.5 * self.target_kl
        actor_loss = policy_loss + self.ent_coef * entropy_loss
        if not stopped and actor_loss.requires_grad:  # not while the actor is frozen
            actor_loss.backward()
        following = next(batches, None)  # no random draw: the epoch's order is drawn
        value_loss = critic.result() if critic is not None else self._value_loss(data, clip_vf)
        if not stopped:
            th.nn.utils.clip_grad_norm_(policy.parameters(), self.max_grad_norm)
            policy.optimizer.step()
        with th.no_grad():
            loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
        losses = _Losses(policy_loss.item(), value_loss.item(), entropy_loss.item(),
                         clip_fraction, approx_kl, loss.item(), stopped)  # fmt: skip
        return losses, following

    def _value_loss(self, data: RolloutBufferSamples, clip_vf: float | None) -> th.Tensor:
        """The critic's loss, after its backward pass (``vf_coef`` times it)."""
        values = self.policy.predict_values(data.observations).flatten()
        if clip_vf is not None:  # the change from the rollout's values, clipped
            values = data.old_values + th.clamp(values - data.old_values, -clip_vf, clip_vf)
        value_loss = F.mse_loss(data.returns, values)
        (self.vf_coef * value_loss).backward()
        return value_loss.detach()

    def _record(self, log: dict[str, list[float]], last: _Losses, clip_range: float,
                clip_vf: float | None) -> None:  # fmt: skip
        """SB3's ``train/`` log of the update."""
        for key, name in _LOSS_KEYS.items():
            self.logger.record(f"train/{name}", float(np.mean(log[key])))
        buf = self.rollout_buffer
        explained = explained_variance(buf.values.flatten(), buf.returns.flatten())
        self.logger.record("train/loss", last.loss)
        self.logger.record("train/explained_variance", explained)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if clip_vf is not None:
            self.logger.record("train/clip_range_vf", clip_vf)


class _DeferredValues:
    """The rollout's critic values, computed on a helper thread while the rollout goes on.

    Every :data:`_CHUNK_STEPS` steps the finished steps' rows go to the helper, which runs
    the critic's hidden layers on them in one pass and its value layer (128 -> 1) on each
    step's rows: a matrix-vector product's bits depend on the number of rows it is given
    (MKL takes them four at a time, the rest one by one), and per step they are the ones
    SB3's loop computes. Below :data:`_BATCHED_ROWS` rows a step the hidden layers'
    products take other paths too, and the whole critic runs step by step.
    """

    def __init__(self, policy: MappoPolicy, observations: np.ndarray,
                 helper: ThreadPoolExecutor) -> None:  # fmt: skip
        self.policy, self.observations, self.helper = policy, observations, helper
        self.batched = observations.shape[1] >= _BATCHED_ROWS
        self.chunks: list[Future[np.ndarray]] = []
        self.terminal: list[tuple[int, int, Future[th.Tensor]]] = []
        self.done = 0

    def time_limit_ends(self, step: int, dones: np.ndarray, infos: list[dict[str, Any]]) -> None:
        """Step ``step``'s time-limit ends: the helper computes their terminal values for
        :meth:`bootstrap`, one row at a time as SB3 does (a 1-row product has other bits)."""
        for idx, done in enumerate(dones):
            info = infos[idx]
            if (
                done
                and info.get("terminal_observation") is not None
                and info.get("TimeLimit.truncated", False)
            ):
                value = self.helper.submit(self._terminal_value, info["terminal_observation"])
                self.terminal.append((step, idx, value))

    def bootstrap(self, rewards: np.ndarray, gamma: float) -> None:
        """Add ``gamma * V(terminal observation)`` to the buffered reward of each time-limit
        end (SB3's GitHub issue #633): SB3's own arithmetic, on the same float32 reward."""
        for step, idx, value in self.terminal:
            rewards[step, idx] += gamma * value.result()

    def _terminal_value(self, observation: np.ndarray) -> th.Tensor:
        with th.inference_mode():
            terminal_obs = self.policy.obs_to_tensor(observation)[0]
            return self.policy.predict_values(terminal_obs)[0]  # type: ignore[arg-type]

    def filled(self, n_steps: int) -> None:
        """The buffer holds ``n_steps`` steps: hand a full chunk to the helper."""
        if n_steps - self.done >= _CHUNK_STEPS:
            self._submit(n_steps)

    def values(self, n_steps: int) -> np.ndarray:
        """``(n_steps, n_envs)`` values of the first ``n_steps`` steps."""
        if n_steps > self.done:
            self._submit(n_steps)
        return np.concatenate([c.result() for c in self.chunks])

    def _submit(self, stop: int) -> None:
        """Hand the steps from the last handed-over one to ``stop`` to the helper."""
        self.chunks.append(self.helper.submit(self._chunk, self.done, stop))
        self.done = stop

    def _chunk(self, start: int, stop: int) -> np.ndarray:
        policy = self.policy
        with th.inference_mode():  # a new thread starts with gradients on
            obs = th.as_tensor(self.observations[start:stop], device=policy.device)
            if not self.batched:
                return np.stack([policy.predict_values(o).cpu().numpy().ravel() for o in obs])
            flat = obs.reshape(-1, obs.shape[-1]).float()
            latent = policy.mlp_extractor.forward_critic(policy.vf_features_extractor(flat))
            latent = latent.reshape(stop - start, obs.shape[1], -1)
            return np.stack([policy.value_net(h).cpu().numpy().ravel() for h in latent])


def _one_thread() -> ThreadPoolExecutor:
    """A one-thread executor whose thread runs torch on one thread (a new thread's OpenMP
    setting would start at the core count)."""
    return ThreadPoolExecutor(1, initializer=th.set_num_threads, initargs=(1,))


class _Losses(NamedTuple):
    """What one minibatch step logs."""

    pg: float
    value: float
    entropy: float
    clip_fraction: float
    approx_kl: float
    loss: float
    stopped: bool


#: Per-minibatch figures and the names SB3 logs their means under.
_LOSS_KEYS = {"entropy": "entropy_loss", "pg": "policy_gradient_loss", "value": "value_loss",
              "approx_kl": "approx_kl", "clip_fraction": "clip_fraction"}  # fmt: skip
