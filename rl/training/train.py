"""Parameter-shared PPO with a MAPPO-style centralised critic: the training loop.

Every drone of every env copy is one slot of :class:`rl.envs.vec_env.DroneVecEnv`; one shared
:class:`rl.agents.policy.MappoPolicy` flies them all. Rewards are normalised with SB3's
``VecNormalize(norm_reward=True)`` as in the paper (observations are already scaled and are
left as they are, so a trained policy needs no statistics to act). ``timesteps`` counts
agent-steps (slot steps), the unit SB3 reports.

Outputs under ``out``: ``policy.zip`` + ``vecnormalize.pkl`` + ``policy.json`` (sidecar:
command, seed, timesteps, wall time, options, evaluation), ``curve.json`` (reward curve),
``checkpoint/`` (periodic and on Ctrl-C; ``resume=True`` continues from it) and ``tb/``
(TensorBoard). Checkpoints and resume live in :mod:`rl.training.checkpoints`, the curve and
its plot in :mod:`rl.training.curves`; :func:`save_checkpoint` and :func:`plot_curve` are
importable from here too, where callers have always found them.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from planner.model.errors import InputError
from rl.agents.numpy_actor import export_actor
from rl.agents.policy import MappoPolicy, SharedPolicy
from rl.agents.scripted import PolicyController
from rl.envs.vec_env import DroneVecEnv
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import PAPER_SCENARIOS, EnvOptions, Scenario, ScenarioConfig
from rl.sim.observations import local_size
from rl.training.checkpoints import SIDECAR_FILE, resume, save_checkpoint
from rl.training.curves import History, curve_point, new_history, plot_curve, save_history
from rl.training.display import TrainDisplay

__all__ = [
    "MIXED_VARIANT",
    "TRAIN_SCENARIOS",
    "TrainConfig",
    "TrainResult",
    "eval_scenarios",
    "plot_curve",
    "save_checkpoint",
    "scenario_copies",
    "train",
]

TRAIN_SCENARIOS = ("paper-s", "paper-m", "paper-l", "mixed")
#: Extra variety for the mixed policy: 6 drones, 6-18 customers, 5 obstacles.
MIXED_VARIANT = ScenarioConfig("mixed-v", 6, 6, 5, 200, customer_sigma_km=1.0, customers_max=18)


@dataclass
class TrainConfig:
    """Everything a training run depends on (the CLI's ``planner train`` maps onto it)."""

    scenario: str = "paper-s"
    timesteps: int = 200_000
    seed: int = 0
    out: str = "runs/ppo"
    critic: str = "central"
    resume: bool = False
    n_steps: int = 128
    batch_size: int = 1024
    n_epochs: int = 10
    learning_rate: float = 5e-4
    ent_coef: float = 0.01
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    vf_coef: float = 0.5
    max_grad_norm: float = 1.0
    eval_every: int = 100_000
    eval_episodes: int = 20
    final_eval_episodes: int = 100
    checkpoint_every: int = 100_000
    progress_bar: bool = True
    tensorboard: bool = True
    verbose: int = 0
    options: EnvOptions = field(default_factory=EnvOptions)

    def command(self) -> str:
        """The ``planner train`` command line equivalent to this config."""
        return (
            f"planner train --scenario {self.scenario} --timesteps {self.timesteps} "
            f"--seed {self.seed} --out {self.out} --critic {self.critic}"
            + (" --resume" if self.resume else "")
        )


@dataclass
class TrainResult:
    """What :func:`train` produced."""

    out: Path
    policy_path: Path
    timesteps: int
    wall_s: float
    interrupted: bool
    evaluations: list[dict[str, Any]]
    final: list[dict[str, Any]]


def scenario_copies(name: str) -> list[Scenario]:
    """The env copies (one VecEnv slot per drone) used to train on ``name``."""
    if name == "paper-s":
        return [PAPER_SCENARIOS["paper-s"]] * 8
    if name == "paper-m":
        return [PAPER_SCENARIOS["paper-m"]] * 4
    if name == "paper-l":
        return [PAPER_SCENARIOS["paper-l"]] * 2
    if name == "mixed":
        s, m, big = (PAPER_SCENARIOS[k] for k in ("paper-s", "paper-m", "paper-l"))
        return [s, s, s, m, m, big, MIXED_VARIANT]
    raise InputError(f"unknown scenario (choose {', '.join(TRAIN_SCENARIOS)})",
                     field="scenario", id=name)  # fmt: skip


def eval_scenarios(name: str) -> list[str]:
    """The paper scenarios a run on ``name`` is evaluated on."""
    return ["paper-s", "paper-m"] if name == "mixed" else [name]


class _Monitor(BaseCallback):
    """Reward curve, periodic evaluation and checkpoints."""

    def __init__(self, cfg: TrainConfig, out: Path, history: History) -> None:
        super().__init__()
        self.cfg = cfg
        self.out = out
        self.history = history
        self._next_eval = cfg.eval_every
        self._next_ckpt = cfg.checkpoint_every
        self.display: TrainDisplay | None = None

    def _on_step(self) -> bool:
        n = self.num_timesteps
        if self.cfg.eval_every > 0 and n >= self._next_eval:
            self._next_eval += self.cfg.eval_every
            assert isinstance(self.model, PPO)
            for row in _evaluate(self.model, self.cfg, self.cfg.eval_episodes):
                row["timesteps"] = n
                self.history["evaluations"].append(row)
                pre = f"eval/{row['scenario']}/"
                self.logger.record(pre + "average_reward", row["average_reward"])
                self.logger.record(pre + "delivered_pct", row["delivered_pct"])
        if self.cfg.checkpoint_every > 0 and n >= self._next_ckpt:
            self._next_ckpt += self.cfg.checkpoint_every
            assert isinstance(self.model, PPO)
            save_checkpoint(self.model, self.out)
        return True

    def _on_rollout_end(self) -> None:
        buf = self.model.ep_info_buffer
        if buf:
            self.history["curve"].append(curve_point(self.num_timesteps, buf))
            self.logger.record("rollout/delivered", self.history["curve"][-1]["delivered"])
            if self.display is not None:
                self.display.latest_return = self.history["curve"][-1]["episode_reward"]
        if self.display is not None:
            self.display.update(self.num_timesteps)

    def _on_training_start(self) -> None:
        if self.cfg.progress_bar and sys.stderr.isatty():
            self.display = TrainDisplay(self.cfg.timesteps, self.num_timesteps)

    def _on_training_end(self) -> None:
        if self.display is not None:
            self.display.close(self.num_timesteps)
            self.display = None


def _evaluate(model: PPO, cfg: TrainConfig, episodes: int) -> list[dict[str, Any]]:
    assert isinstance(model.policy, MappoPolicy)
    pol = SharedPolicy(model.policy, cfg.options)
    rows = []
    for sc in eval_scenarios(cfg.scenario):
        row = evaluate_controller(PolicyController(pol, "ppo"), sc, episodes, options=cfg.options)
        rows.append(row.to_dict())
    model.policy.train()
    return rows


def _options_dict(opt: EnvOptions) -> dict[str, Any]:
    return asdict(opt)


def _check(cfg: TrainConfig) -> None:
    if cfg.critic not in ("central", "local"):
        raise InputError("must be 'central' or 'local'", field="critic", id=cfg.critic)
    if cfg.timesteps <= 0:
        raise InputError("must be > 0", field="timesteps", id=str(cfg.timesteps))


def _new_model(cfg: TrainConfig, env: VecNormalize, out: Path) -> PPO:
    """A fresh PPO with the shared MAPPO/IPPO policy and ``cfg``'s hyperparameters."""
    return PPO(
        MappoPolicy,
        env,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        learning_rate=cfg.learning_rate,
        ent_coef=cfg.ent_coef,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        clip_range=cfg.clip_range,
        vf_coef=cfg.vf_coef,
        max_grad_norm=cfg.max_grad_norm,
        policy_kwargs={
            "local_dim": local_size(cfg.options),
            "n_actions": cfg.options.n_actions,
            "critic": cfg.critic,
            "use_mask": cfg.options.action_mask,
            "optimizer_kwargs": {"eps": 1e-5},
        },
        tensorboard_log=str(out / "tb") if cfg.tensorboard else None,
        seed=cfg.seed,
        device="cpu",
        verbose=cfg.verbose,
    )


def _learn(model: PPO, cfg: TrainConfig, out: Path, history: History) -> tuple[float, bool]:
    """Train up to ``cfg.timesteps``; ``(wall s of this session, interrupted by Ctrl-C)``."""
    remaining = max(0, cfg.timesteps - int(model.num_timesteps))
    start = time.perf_counter()
    try:
        if remaining:
            model.learn(
                remaining,
                callback=_Monitor(cfg, out, history),
                progress_bar=False,  # our own display: steps, agent-steps/s, latest return
                reset_num_timesteps=not cfg.resume,
                tb_log_name=f"ppo_{cfg.critic}",
            )
    except KeyboardInterrupt:
        return time.perf_counter() - start, True
    return time.perf_counter() - start, False


def _sidecar(
    cfg: TrainConfig,
    model: PPO,
    slots: int,
    wall: float,
    interrupted: bool,
    commands: list[str],
    final: list[dict[str, Any]],
) -> dict[str, Any]:
    """``policy.json``: how the policy was trained, and its final evaluation."""
    return {
        "command": cfg.command(),
        "commands": [*commands, cfg.command()],
        "scenario": cfg.scenario,
        "critic": cfg.critic,
        "seed": cfg.seed,
        "timesteps": int(model.num_timesteps),
        "wall_s": round(wall, 1),
        "interrupted": interrupted,
        "slots": slots,
        "options": _options_dict(cfg.options),
        "hyperparameters": {
            k: v for k, v in asdict(cfg).items() if k not in ("options", "out", "resume")
        },
        "evaluation": final,
    }


def train(config: TrainConfig) -> TrainResult:
    """Train a shared policy; see the module docstring for what is written where.

    Raises
    ------
    planner.model.errors.InputError
        Unknown scenario or critic, non-positive timesteps, resume without a checkpoint.
    """
    cfg = config
    _check(cfg)
    copies = scenario_copies(cfg.scenario)
    th.set_num_threads(1)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    venv = DroneVecEnv(copies, cfg.options, seed=cfg.seed)
    if cfg.resume:
        run = resume(out, venv)
        env, model, history = run.env, run.model, run.history
        prior_wall, commands = run.prior_wall_s, run.commands
    else:
        env = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=cfg.gamma)
        model = _new_model(cfg, env, out)
        history, prior_wall, commands = new_history(), 0.0, []
    session_s, interrupted = _learn(model, cfg, out, history)
    wall = prior_wall + session_s
    save_checkpoint(model, out, wall)
    save_history(out, history)
    final: list[dict[str, Any]] = []
    if not interrupted and cfg.final_eval_episodes > 0:
        final = _evaluate(model, cfg, cfg.final_eval_episodes)
    policy_path = out / "policy.zip"
    model.save(policy_path)
    # the torch-free actor the hybrid planner flies with (rl.agents.numpy_actor)
    assert isinstance(model.policy, MappoPolicy)
    export_actor(SharedPolicy(model.policy, cfg.options), policy_path)
    env.save(str(out / "vecnormalize.pkl"))
    side = _sidecar(cfg, model, venv.num_envs, wall, interrupted, commands, final)
    (out / SIDECAR_FILE).write_text(json.dumps(side, indent=2))
    env.close()
    return TrainResult(
        out, policy_path, int(model.num_timesteps), wall, interrupted, history["evaluations"], final
    )
