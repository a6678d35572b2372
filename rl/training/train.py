"""Parameter-shared PPO with a MAPPO-style centralised critic (one readable module).

Every drone of every env copy is one slot of :class:`rl.envs.vec_env.DroneVecEnv`; one shared
:class:`rl.agents.policy.MappoPolicy` flies them all. Rewards are normalised with SB3's
``VecNormalize(norm_reward=True)`` as in the paper (observations are already scaled and are
left as they are, so a trained policy needs no statistics to act). ``timesteps`` counts
agent-steps (slot steps), the unit SB3 reports.

Outputs under ``out``: ``policy.zip`` + ``vecnormalize.pkl`` + ``policy.json`` (sidecar:
command, seed, timesteps, wall time, options, evaluation), ``curve.json`` (reward curve),
``checkpoint/`` (periodic and on Ctrl-C; ``resume=True`` continues from it) and ``tb/``
(TensorBoard).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from planner.model.errors import InputError
from rl.agents.policy import MappoPolicy, SharedPolicy
from rl.agents.scripted import PolicyController
from rl.envs.vec_env import DroneVecEnv
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import PAPER_SCENARIOS, EnvOptions, Scenario, ScenarioConfig
from rl.sim.observations import local_size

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

    def __init__(self, cfg: TrainConfig, out: Path, history: dict[str, list[Any]]) -> None:
        super().__init__()
        self.cfg = cfg
        self.out = out
        self.history = history
        self._next_eval = cfg.eval_every
        self._next_ckpt = cfg.checkpoint_every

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
            self.history["curve"].append(
                {
                    "timesteps": self.num_timesteps,
                    "episode_reward": float(np.mean([e["r"] for e in buf])),
                    "delivered": float(np.mean([e.get("delivered", np.nan) for e in buf])),
                }
            )
            self.logger.record("rollout/delivered", self.history["curve"][-1]["delivered"])


def _evaluate(model: PPO, cfg: TrainConfig, episodes: int) -> list[dict[str, Any]]:
    assert isinstance(model.policy, MappoPolicy)
    pol = SharedPolicy(model.policy, cfg.options)
    rows = []
    for sc in eval_scenarios(cfg.scenario):
        row = evaluate_controller(PolicyController(pol, "ppo"), sc, episodes, options=cfg.options)
        rows.append(row.to_dict())
    model.policy.train()
    return rows


def save_checkpoint(model: PPO, out: Path, wall_s: float | None = None) -> None:
    """Model, VecNormalize statistics and the step count under ``out/checkpoint``."""
    ck = out / "checkpoint"
    ck.mkdir(parents=True, exist_ok=True)
    model.save(ck / "model.zip")
    env = model.get_env()
    if isinstance(env, VecNormalize):
        env.save(str(ck / "vecnormalize.pkl"))
    state: dict[str, float] = {"timesteps": int(model.num_timesteps)}
    if wall_s is not None:
        state["wall_s"] = round(wall_s, 1)
    (ck / "state.json").write_text(json.dumps(state))


def _options_dict(opt: EnvOptions) -> dict[str, Any]:
    return asdict(opt)


def train(config: TrainConfig) -> TrainResult:
    """Train a shared policy; see the module docstring for what is written where.

    Raises
    ------
    planner.model.errors.InputError
        Unknown scenario or critic, non-positive timesteps, resume without a checkpoint.
    """
    cfg = config
    if cfg.critic not in ("central", "local"):
        raise InputError("must be 'central' or 'local'", field="critic", id=cfg.critic)
    if cfg.timesteps <= 0:
        raise InputError("must be > 0", field="timesteps", id=str(cfg.timesteps))
    copies = scenario_copies(cfg.scenario)
    th.set_num_threads(1)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    venv = DroneVecEnv(copies, cfg.options, seed=cfg.seed)
    ck = out / "checkpoint"
    history: dict[str, list[Any]] = {"curve": [], "evaluations": []}
    prior_wall = 0.0
    commands: list[str] = []
    if cfg.resume:
        if not (ck / "model.zip").exists():
            raise InputError("no checkpoint to resume from", field="resume", id=str(ck))
        env = VecNormalize.load(str(ck / "vecnormalize.pkl"), venv)
        model = PPO.load(
            ck / "model.zip", env=env, device="cpu", custom_objects={"policy_class": MappoPolicy}
        )
        old = out / "curve.json"
        if old.exists():
            history = json.loads(old.read_text())
        state = json.loads((ck / "state.json").read_text())
        side = out / "policy.json"
        before = json.loads(side.read_text()) if side.exists() else {}
        prior_wall = float(state.get("wall_s", before.get("wall_s", 0.0)))
        commands = list(before.get("commands", [before["command"]] if "command" in before else []))
    else:
        env = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=cfg.gamma)
        model = PPO(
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
    remaining = max(0, cfg.timesteps - int(model.num_timesteps))
    start = time.perf_counter()
    interrupted = False
    try:
        if remaining:
            model.learn(
                remaining,
                callback=_Monitor(cfg, out, history),
                progress_bar=cfg.progress_bar,
                reset_num_timesteps=not cfg.resume,
                tb_log_name=f"ppo_{cfg.critic}",
            )
    except KeyboardInterrupt:
        interrupted = True
    wall = prior_wall + time.perf_counter() - start
    save_checkpoint(model, out, wall)
    (out / "curve.json").write_text(json.dumps(history))
    final: list[dict[str, Any]] = []
    if not interrupted and cfg.final_eval_episodes > 0:
        final = _evaluate(model, cfg, cfg.final_eval_episodes)
    policy_path = out / "policy.zip"
    model.save(policy_path)
    env.save(str(out / "vecnormalize.pkl"))
    sidecar = {
        "command": cfg.command(),
        "commands": [*commands, cfg.command()],
        "scenario": cfg.scenario,
        "critic": cfg.critic,
        "seed": cfg.seed,
        "timesteps": int(model.num_timesteps),
        "wall_s": round(wall, 1),
        "interrupted": interrupted,
        "slots": venv.num_envs,
        "options": _options_dict(cfg.options),
        "hyperparameters": {
            k: v for k, v in asdict(cfg).items() if k not in ("options", "out", "resume")
        },
        "evaluation": final,
    }
    (out / "policy.json").write_text(json.dumps(sidecar, indent=2))
    env.close()
    return TrainResult(
        out, policy_path, int(model.num_timesteps), wall, interrupted, history["evaluations"], final
    )


def plot_curve(runs: list[str | Path], png: str | Path) -> None:
    """Reward curve PNG (team episode return vs agent-steps) of training runs.

    Each entry of ``runs`` is a run directory or a ``curve.json`` file (the shipped policies
    keep theirs as ``rl/policies/<name>.curve.json``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 3.8), dpi=100)
    for d in runs:
        p = Path(d)
        f = p / "curve.json" if p.is_dir() else p
        hist = json.loads(f.read_text())
        xs = [c["timesteps"] for c in hist["curve"]]
        ys = [c["episode_reward"] for c in hist["curve"]]
        label = p.name if p.is_dir() else p.name.removesuffix(".curve.json")
        ax.plot(xs, ys, label=label)
    ax.set_xlabel("agent-steps")
    ax.set_ylabel("mean team episode return")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)
