"""MATD3 / MADDPG training: :func:`train_offpolicy`, a CleanRL-style loop over TorchRL parts.

Each iteration: the shared actor (plus annealed Gaussian noise; uniform actions before
``learning_starts``) picks every slot's action, :class:`~rl.offpolicy.joint_env.JointEnv`
advances every env copy once, the transition of each copy goes into the replay buffer, and
``updates_per_step`` gradient steps follow. MATD3 updates its twin critics every step and
the actor and the target networks every ``policy_delay`` steps; MADDPG updates all every
step. Rewards are per drone (the environment's), scaled by ``reward_scale``.

Outputs under ``out`` (the same behaviours as the PPO path, :mod:`rl.training.train`):
``policy.pt`` + ``policy.json`` (sidecar: exact command(s), seed, agent-steps, wall time, peak
memory, options, hyperparameters, final evaluation), ``curve.json`` (the PPO path's format,
:mod:`rl.training.curves`), ``checkpoint/`` (every ``checkpoint_every`` agent-steps, on
Ctrl-C and at the end; ``resume=True`` continues from it, :mod:`rl.offpolicy.checkpoint`).
"""

from __future__ import annotations

import json
import logging
import resource
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from rl.agents.scripted import PolicyController
from rl.evaluation.tables import evaluate_controller
from rl.offpolicy.checkpoint import load_checkpoint, save_checkpoint
from rl.offpolicy.config import OffPolicyConfig
from rl.offpolicy.joint_env import JointEnv, Transition
from rl.offpolicy.nets import ActorNet, Learner, make_learner
from rl.offpolicy.policy import POLICY_FILE, DeterministicActor, save_actor
from rl.training.curves import History, curve_point, load_history, new_history, save_history
from rl.training.device import resolve_device
from rl.training.display import TrainDisplay
from rl.training.train import eval_scenarios, scenario_copies

SIDECAR_FILE = "policy.json"
#: Called after every vector step with the agent-steps so far (tests raise
#: KeyboardInterrupt from it to exercise the Ctrl-C path).
StepHook = Callable[[int], None]


@dataclass
class OffPolicyResult:
    """What :func:`train_offpolicy` produced."""

    out: Path
    policy_path: Path
    timesteps: int
    wall_s: float
    interrupted: bool
    peak_rss_mb: float
    #: Agent-steps per second of this session (collection and updates together).
    agent_steps_per_s: float
    evaluations: list[dict[str, Any]]
    final: list[dict[str, Any]]


@dataclass
class _Run:
    """The mutable state of a run besides the networks."""

    steps: int = 0
    updates: int = 0
    #: Copy-transitions written into this session's buffer (its ring cursor is this mod
    #: capacity; a restore writes the saved rows afresh, oldest first).
    written: int = 0
    prior_wall_s: float = 0.0
    commands: list[str] = field(default_factory=list)
    history: History = field(default_factory=new_history)
    episodes: deque[dict[str, Any]] = field(default_factory=lambda: deque(maxlen=100))
    next_curve: int = 0
    next_eval: int = 0
    next_ckpt: int = 0


class _Trainer:
    """One run's environment, learner, optimizers and replay buffer."""

    def __init__(self, cfg: OffPolicyConfig, device: torch.device) -> None:
        self.cfg, self.device = cfg, device
        torch.manual_seed(cfg.seed)
        self.rng = np.random.default_rng(cfg.seed)
        self.env = JointEnv(scenario_copies(cfg.scenario) * cfg.copies_factor, cfg.options,
                            seed=cfg.seed)  # fmt: skip
        noise_steps = cfg.noise_decay_steps // self.env.agent_steps
        self.learner: Learner = make_learner(cfg, self.env.obs_dim, self.env.n_slots,
                                             noise_steps, device)  # fmt: skip
        self.opt_actor = torch.optim.Adam(self.learner.actor_params, lr=cfg.actor_lr)
        self.opt_critic = torch.optim.Adam(self.learner.critic_params, lr=cfg.critic_lr)
        self.buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(cfg.buffer_size, device=device), batch_size=cfg.batch_size
        )
        self.run = _Run(next_curve=cfg.curve_every, next_eval=cfg.eval_every,
                        next_ckpt=cfg.checkpoint_every)  # fmt: skip

    @property
    def actor_net(self) -> ActorNet:
        """The shared actor network (its parameters are the loss module's)."""
        net = self.learner.actor.module
        assert isinstance(net, ActorNet)
        return net

    # -- checkpoints ------------------------------------------------------------------------
    def state(self, wall_s: float) -> dict[str, Any]:
        """Everything :meth:`restore` needs to continue the run."""
        r = self.run
        return {
            "algo": self.cfg.algo, "steps": r.steps, "updates": r.updates, "wall_s": wall_s,
            "commands": [*r.commands, self.cfg.command()],
            "next": (r.next_curve, r.next_eval, r.next_ckpt), "episodes": list(r.episodes),
            "loss": self.learner.loss.state_dict(), "noise": self.learner.noise.state_dict(),
            "opt_actor": self.opt_actor.state_dict(), "opt_critic": self.opt_critic.state_dict(),
            "written": r.written,
            "buffer": self._buffer_rows() if self.cfg.checkpoint_buffer else None,
            "torch_rng": torch.get_rng_state(), "rng": self.rng.bit_generator.state,
            "env_rngs": self.env.rng_states(), "cuda_rng": self._cuda_rng(),
        }  # fmt: skip

    def _cuda_rng(self) -> torch.Tensor | None:
        """The GPU's torch generator, when the run is on one: there the replay sampling, the
        exploration noise and TD3's target smoothing draw from it, not from the CPU's."""
        return torch.cuda.get_rng_state(self.device) if self.device.type == "cuda" else None

    def restore(self, state: dict[str, Any], history: History) -> None:
        """Continue from a checkpoint ``state`` (see :mod:`rl.offpolicy.checkpoint`)."""
        r = self.run
        r.steps, r.updates, r.prior_wall_s = state["steps"], state["updates"], state["wall_s"]
        r.commands, r.history = list(state["commands"]), history
        r.next_curve, r.next_eval, r.next_ckpt = state["next"]
        r.episodes.extend(state["episodes"])
        self.learner.loss.load_state_dict(state["loss"])
        self.learner.noise.load_state_dict(state["noise"])
        self.opt_actor.load_state_dict(state["opt_actor"])
        self.opt_critic.load_state_dict(state["opt_critic"])
        if state["buffer"] is not None:
            self.buffer.extend(state["buffer"].to(self.device))
            r.written = len(state["buffer"])
        torch.set_rng_state(state["torch_rng"])
        # A run resumed on another kind of device goes on, but not with its random stream.
        if state.get("cuda_rng") is not None and self.device.type == "cuda":
            torch.cuda.set_rng_state(state["cuda_rng"], self.device)
        self.rng.bit_generator.state = state["rng"]
        self.env.restart(state["env_rngs"])

    def _buffer_rows(self) -> TensorDict | None:
        """The filled rows of the replay buffer, oldest first (not its whole capacity), or
        None before the first row (a run stopped before its first step).

        Extending an empty buffer with them restores the same contents and the same
        eviction order: the next write replaces the oldest row.
        """
        n = len(self.buffer)
        if n == 0:  # the storage is not even laid out yet
            return None
        cursor = self.run.written % self.cfg.buffer_size if n == self.cfg.buffer_size else 0
        idx = (torch.arange(n) + cursor) % n
        # the buffer's own "index" entry is where a row sits; it is rewritten on extend
        rows: TensorDict = self.buffer.storage.get(idx).exclude("index").to("cpu")
        return rows

    # -- one iteration ----------------------------------------------------------------------
    def collect(self) -> Transition:
        """Act in every copy once and store the copies' transitions."""
        env, cfg = self.env, self.cfg
        obs = torch.from_numpy(env.obs.copy()).to(self.device)
        mask = torch.from_numpy(env.mask.copy()).unsqueeze(-1).to(self.device)
        td = TensorDict({"agents": {"observation": obs, "mask": mask}},
                        batch_size=[env.n_copies], device=self.device)  # fmt: skip
        if self.run.steps < cfg.learning_starts:
            act = torch.from_numpy(env.random_actions(self.rng)).to(self.device)
        else:
            with torch.no_grad():
                act = self.learner.explore(td).get(("agents", "action"))
        act = torch.where(mask, act, torch.zeros_like(act))
        tr = env.step(act.cpu().numpy())
        self.learner.noise.step()
        td.set(("agents", "action"), act)
        nxt = {"observation": tr.next_obs, "mask": tr.next_mask[..., None],
               "reward": tr.reward[..., None] * cfg.reward_scale,
               "done": tr.done[..., None], "terminated": tr.terminated[..., None]}  # fmt: skip
        td.set("next", TensorDict({"agents": {k: torch.from_numpy(np.ascontiguousarray(v))
                                              for k, v in nxt.items()}},
                                  batch_size=[env.n_copies]).to(self.device))  # fmt: skip
        self.buffer.extend(td)
        self.run.written += env.n_copies
        self.run.steps += env.agent_steps
        self.run.episodes.extend(tr.episodes)
        return tr

    def _clipped_step(self, loss: torch.Tensor, opt: torch.optim.Optimizer,
                      params: list[torch.nn.Parameter]) -> None:  # fmt: skip
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, self.cfg.max_grad_norm)
        opt.step()

    def update(self) -> None:
        """One gradient step of the critic(s); of the actor and targets when due."""
        cfg, lr = self.cfg, self.learner
        batch = self.buffer.sample()
        self.run.updates += 1
        if cfg.algo == "matd3":
            q_loss, _ = lr.loss.value_loss(batch)  # type: ignore[operator]
            self._clipped_step(q_loss, self.opt_critic, lr.critic_params)
            if self.run.updates % cfg.policy_delay == 0:
                a_loss, _ = lr.loss.actor_loss(batch)  # type: ignore[operator]
                self._clipped_step(a_loss, self.opt_actor, lr.actor_params)
                lr.updater.step()
            return
        q_loss, _ = lr.loss.loss_value(batch)  # type: ignore[operator]
        self._clipped_step(q_loss, self.opt_critic, lr.critic_params)
        a_loss, _ = lr.loss.loss_actor(batch)  # type: ignore[operator]
        self._clipped_step(a_loss, self.opt_actor, lr.actor_params)
        lr.updater.step()

    def evaluate(self, episodes: int) -> list[dict[str, Any]]:
        """Deterministic evaluation rows (:func:`rl.evaluation.tables.evaluate_controller`)."""
        pol = DeterministicActor(self.actor_net, self.cfg.options)
        rows = [evaluate_controller(PolicyController(pol, self.cfg.algo), sc, episodes,
                                    options=self.cfg.options).to_dict()
                for sc in eval_scenarios(self.cfg.scenario)]  # fmt: skip
        self.actor_net.train()
        return rows


def _periodic(tr: _Trainer, out: Path, session_start: float) -> None:
    """Curve points, evaluations and checkpoints that are due."""
    cfg, r = tr.cfg, tr.run
    if cfg.curve_every and r.steps >= r.next_curve:
        r.next_curve += cfg.curve_every
        if r.episodes:
            r.history["curve"].append(curve_point(r.steps, r.episodes))
    if cfg.eval_every and r.steps >= r.next_eval:
        r.next_eval += cfg.eval_every
        for row in tr.evaluate(cfg.eval_episodes):
            r.history["evaluations"].append({**row, "timesteps": r.steps})
    if cfg.checkpoint_every and r.steps >= r.next_ckpt:
        r.next_ckpt += cfg.checkpoint_every
        save_checkpoint(out, tr.state(r.prior_wall_s + time.perf_counter() - session_start))
        save_history(out, r.history)


def _loop(tr: _Trainer, out: Path, hook: StepHook | None) -> tuple[float, bool]:
    """Train up to ``cfg.timesteps``; ``(wall s of this session, interrupted by Ctrl-C)``."""
    cfg, r = tr.cfg, tr.run
    display = None
    if cfg.progress_bar and sys.stderr.isatty():
        display = TrainDisplay(cfg.timesteps, r.steps)
    start = time.perf_counter()
    interrupted = False
    try:
        while r.steps < cfg.timesteps:
            tr.collect()
            if r.steps >= cfg.learning_starts and len(tr.buffer) >= cfg.batch_size:
                for _ in range(cfg.updates_per_step):
                    tr.update()
            _periodic(tr, out, start)
            if display is not None:
                if r.episodes:
                    display.latest_return = float(np.mean([e["r"] for e in r.episodes]))
                display.update(r.steps)
            if hook is not None:
                hook(r.steps)
    except KeyboardInterrupt:
        interrupted = True
    if display is not None:
        display.close(r.steps)
    return time.perf_counter() - start, interrupted


def _peak_rss_mb() -> float:
    """Peak resident memory of this process (``ru_maxrss``, KiB on Linux), in MiB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _peak_gpu_mb(device: torch.device) -> float | None:
    """Peak GPU memory torch allocated in this process, in MiB (None on the CPU)."""
    if device.type != "cuda":
        return None
    return round(torch.cuda.max_memory_allocated(device) / 2**20, 1)


def _sidecar(tr: _Trainer, wall: float, session: tuple[float, int], interrupted: bool,
             final: list[dict[str, Any]]) -> dict[str, Any]:  # fmt: skip
    """``policy.json``: how the policy was trained, and its final evaluation."""
    cfg, r = tr.cfg, tr.run
    hyper = {k: v for k, v in asdict(cfg).items() if k not in ("options", "out", "resume")}
    return {
        "command": cfg.command(), "commands": [*r.commands, cfg.command()], "algo": cfg.algo,
        "scenario": cfg.scenario, "seed": cfg.seed, "timesteps": r.steps,
        "wall_s": round(wall, 1), "peak_rss_mb": round(_peak_rss_mb(), 1),
        "agent_steps_per_s": round(session[1] / max(session[0], 1e-9), 1),
        "interrupted": interrupted, "copies": tr.env.n_copies, "slots": tr.env.n_slots,
        "device": str(tr.device), "peak_gpu_mb": _peak_gpu_mb(tr.device),
        "updates": r.updates, "options": asdict(cfg.options),
        "hyperparameters": hyper, "evaluation": final,
    }  # fmt: skip


def train_offpolicy(config: OffPolicyConfig, hook: StepHook | None = None) -> OffPolicyResult:
    """Train MATD3 or MADDPG; see the module docstring for what is written where.

    Raises
    ------
    planner.model.errors.InputError
        Resume without a checkpoint (or with one of the other algorithm), ``cuda`` where
        torch sees no GPU (before anything is written); the config's own checks run when it
        is built.
    """
    cfg = config
    device = resolve_device(cfg.device)
    torch.set_num_threads(1)
    logging.getLogger("torchrl").setLevel(logging.WARNING)  # its buffer logs every allocation
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    tr = _Trainer(cfg, device)
    if cfg.resume:
        tr.restore(load_checkpoint(out, cfg.algo), load_history(out))
    steps0 = tr.run.steps
    session_s, interrupted = _loop(tr, out, hook)
    wall = tr.run.prior_wall_s + session_s
    save_checkpoint(out, tr.state(wall))
    save_history(out, tr.run.history)
    final: list[dict[str, Any]] = []
    if not interrupted and cfg.final_eval_episodes > 0:
        final = tr.evaluate(cfg.final_eval_episodes)
    policy_path = out / POLICY_FILE
    save_actor(tr.actor_net, policy_path, cfg.algo)
    session = (session_s, tr.run.steps - steps0)
    side = _sidecar(tr, wall, session, interrupted, final)
    (out / SIDECAR_FILE).write_text(json.dumps(side, indent=2))
    return OffPolicyResult(out, policy_path, tr.run.steps, wall, interrupted,
                           side["peak_rss_mb"], side["agent_steps_per_s"],
                           tr.run.history["evaluations"], final)  # fmt: skip
