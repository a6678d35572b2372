"""Parameter-shared PPO with a MAPPO-style centralised critic: the training loop.

Every drone of every env copy is one slot of :class:`rl.envs.vec_env.DroneVecEnv`; one shared
:class:`rl.agents.policy.MappoPolicy` flies them all: a diagonal Gaussian over the velocity
command with continuous actions (the default, ``EnvOptions(actions="continuous")``), a
masked categorical with the compass action sets. The algorithm is SB3's PPO, run by
:class:`rl.training.ppo.SharedPPO` (the critic once per rollout, the actor's and critic's
update passes side by side; same parameters). ``device`` is handed to it (checked by
:func:`rl.training.device.resolve_device`: ``"cuda"`` without a GPU is an error, ``"auto"``
takes the CPU then; ``policy.json`` records the device it ran on). Rewards are normalised with SB3's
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
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from planner.model.errors import InputError
from rl.agents.numpy_actor import export_actor
from rl.agents.policy import ACTOR_HEADS, MappoPolicy, SharedPolicy
from rl.agents.scripted import PolicyController
from rl.agents.turns import TurnGeometry
from rl.envs.vec_env import DroneVecEnv
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import PAPER_SCENARIOS, EnvOptions, RewardConfig, Scenario, ScenarioConfig
from rl.sim.observations import local_size
from rl.training.checkpoints import SIDECAR_FILE, resume, save_checkpoint
from rl.training.curves import History, curve_point, new_history, plot_curve, save_history
from rl.training.device import resolve_device
from rl.training.display import TrainDisplay
from rl.training.imitation import freeze_actor, warm_start
from rl.training.ppo import SharedPPO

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
    #: torch device of SB3's PPO (``"cpu"``, ``"cuda"``, ``"auto"``).
    device: str = "cpu"
    #: torch threads of each product in PPO's update. 1 (the fastest on 2 cores): the
    #: actor's and the critic's passes run side by side, one thread each, with the results
    #: of one after the other (:class:`rl.training.ppo.SharedPPO`); N > 1: one pass at a
    #: time on N threads. A run is reproducible for a given count, not across counts (the
    #: products on N threads split their sums differently).
    update_threads: int = 1
    n_steps: int = 128
    batch_size: int = 1024
    #: 5 passes over each rollout (MAPPO's setting for hard tasks; half of SB3's 10, which
    #: spent 60 % of training time in the update).
    n_epochs: int = 5
    learning_rate: float = 5e-4
    #: Entropy bonus; None is 0.01 for discrete actions and 0 for the Gaussian head, whose
    #: log-std is learned (a bonus would hold the exploration noise up).
    ent_coef: float | None = None
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    vf_coef: float = 0.5
    max_grad_norm: float = 1.0
    #: Drone-steps of scripted demonstrations the actor imitates before PPO starts (0: none;
    #: continuous actions only; see :mod:`rl.training.imitation`).
    imitation_steps: int = 0
    #: Imitation rounds: 1 clones the teacher's own flights; each further round adds as many
    #: drone-steps flown by the clone and labelled by the teacher (DAgger).
    imitation_rounds: int = 1
    #: Agent-steps at the start of PPO during which only the critic is trained.
    critic_warmup: int = 0
    #: The continuous actor's head: ``"pointer-turn"`` (weights over the observation's waypoint
    #: directions, turned by one of the teacher's turns, scored with the neighbours'
    #: closeness), ``"pointer"`` (no turns) or ``"mlp"`` (a linear head); see
    #: :mod:`rl.agents.policy` and :mod:`rl.agents.heads`.
    actor: str = "pointer-turn"
    #: How a ``"pointer-turn"`` head scores its turns: ``"closeness"`` (the MLP's scores plus
    #: learned weights on the neighbours' closeness, :mod:`rl.agents.turns`) or ``"mlp"``
    #: (the MLP's alone; the ablation).
    turn_scores: str = "closeness"
    #: Width of the actor's two hidden layers (the critic's are 128).
    actor_hidden: int = 64
    eval_every: int = 100_000
    eval_episodes: int = 20
    final_eval_episodes: int = 100
    checkpoint_every: int = 100_000
    progress_bar: bool = True
    tensorboard: bool = True
    verbose: int = 0
    #: Continuous velocity commands by default (the shipped policies fly straight).
    options: EnvOptions = field(default_factory=lambda: EnvOptions(actions="continuous"))

    def command(self) -> str:
        """The ``planner train`` command line equivalent to this config: every learning
        setting that differs from its default is spelled as ``--name-with-dashes VALUE``."""
        base = (
            f"planner train --scenario {self.scenario} --timesteps {self.timesteps} "
            f"--seed {self.seed} --out {self.out} --critic {self.critic}"
        )
        default = TrainConfig()
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _SPELLED or value == getattr(default, f.name):
                continue
            base += f" --{f.name.replace('_', '-')} {value}"
        base += self.options.task_flags()
        default_reward = RewardConfig()
        for f in fields(self.options.reward):
            value = getattr(self.options.reward, f.name)
            if value != getattr(default_reward, f.name):
                base += f" --reward {f.name}={value}"
        return base + (" --resume" if self.resume else "")

    @property
    def entropy(self) -> float:
        """The entropy coefficient in use (see ``ent_coef``)."""
        if self.ent_coef is not None:
            return self.ent_coef
        return 0.0 if self.options.continuous else 0.01


#: Fields :meth:`TrainConfig.command` spells in its fixed part, or not at all (run-time
#: display and logging, and the options, which go to the sidecar).
_SPELLED = frozenset(("scenario", "timesteps", "seed", "out", "critic", "resume", "progress_bar",
                      "tensorboard", "verbose", "options", "eval_every", "eval_episodes",
                      "final_eval_episodes", "checkpoint_every"))  # fmt: skip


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
    """The paper scenarios a run on ``name`` is evaluated on (mixed: all three sizes)."""
    return ["paper-s", "paper-m", "paper-l"] if name == "mixed" else [name]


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
            assert isinstance(self.model, SharedPPO)
            for row in _evaluate(self.model, self.cfg, self.cfg.eval_episodes):
                row["timesteps"] = n
                self.history["evaluations"].append(row)
                pre = f"eval/{row['scenario']}/"
                self.logger.record(pre + "average_reward", row["average_reward"])
                self.logger.record(pre + "delivered_pct", row["delivered_pct"])
        if self.cfg.checkpoint_every > 0 and n >= self._next_ckpt:
            self._next_ckpt += self.cfg.checkpoint_every
            assert isinstance(self.model, SharedPPO)
            save_checkpoint(self.model, self.out)
        return True

    def _on_rollout_end(self) -> None:
        if self.cfg.critic_warmup and self.num_timesteps >= self.cfg.critic_warmup:
            assert isinstance(self.model.policy, MappoPolicy)
            freeze_actor(self.model.policy, False)  # the update after this rollout trains both
        buf = self.model.ep_info_buffer
        if buf:
            self.history["curve"].append(curve_point(self.num_timesteps, buf))
            self.logger.record("rollout/delivered", self.history["curve"][-1]["delivered"])
            if self.display is not None:
                self.display.latest_return = self.history["curve"][-1]["episode_reward"]
        if self.display is not None:
            self.display.update(self.num_timesteps)

    def _on_training_start(self) -> None:
        # a resumed run's next evaluation and checkpoint follow from its step count
        n = self.num_timesteps
        if self.cfg.eval_every > 0:
            self._next_eval = (n // self.cfg.eval_every + 1) * self.cfg.eval_every
        if self.cfg.checkpoint_every > 0:
            self._next_ckpt = (n // self.cfg.checkpoint_every + 1) * self.cfg.checkpoint_every
        if self.cfg.progress_bar and sys.stderr.isatty():
            self.display = TrainDisplay(self.cfg.timesteps, self.num_timesteps)

    def _on_training_end(self) -> None:
        if self.display is not None:
            self.display.close(self.num_timesteps)
            self.display = None


def _evaluate(model: SharedPPO, cfg: TrainConfig, episodes: int) -> list[dict[str, Any]]:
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
    if cfg.actor not in ACTOR_HEADS:
        raise InputError(f"must be one of {', '.join(ACTOR_HEADS)}", field="actor", id=cfg.actor)
    if cfg.turn_scores not in ("closeness", "mlp"):
        raise InputError("must be 'closeness' or 'mlp'", field="turn_scores", id=cfg.turn_scores)
    if cfg.imitation_rounds < 1:
        raise InputError("must be >= 1", field="imitation_rounds", id=str(cfg.imitation_rounds))
    if cfg.timesteps <= 0:
        raise InputError("must be > 0", field="timesteps", id=str(cfg.timesteps))
    if cfg.update_threads < 1:
        raise InputError("must be >= 1", field="update_threads", id=str(cfg.update_threads))
    if cfg.imitation_steps and not cfg.options.continuous:
        raise InputError("needs continuous actions", field="imitation_steps",
                         id=str(cfg.imitation_steps))  # fmt: skip


def _turn_geometry(cfg: TrainConfig) -> tuple[float, float, float, float] | None:
    """The ``"pointer-turn"`` head's geometry: the training scenarios' drones (one speed)."""
    if cfg.actor != "pointer-turn" or not cfg.options.continuous or cfg.turn_scores == "mlp":
        return None
    speeds = {sc.drone.speed_kmh for sc in scenario_copies(cfg.scenario)}
    if len(speeds) != 1:
        raise InputError("a pointer-turn actor trains on one drone speed", field="scenario",
                         id=cfg.scenario)  # fmt: skip
    return TurnGeometry.of(cfg.options, speeds.pop()).as_tuple()


def _new_model(cfg: TrainConfig, env: VecNormalize, out: Path, device: th.device) -> SharedPPO:
    """A fresh PPO with the shared MAPPO/IPPO policy and ``cfg``'s hyperparameters."""
    return SharedPPO(
        MappoPolicy,
        env,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        learning_rate=cfg.learning_rate,
        ent_coef=cfg.entropy,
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
            "actor_head": cfg.actor if cfg.options.continuous else "mlp",
            "k_customers": cfg.options.k_customers,
            "turn_geometry": _turn_geometry(cfg),
            "hidden": cfg.actor_hidden,
            # foreach: Adam steps all parameters in one call (0.54 ms instead of 0.82 ms
            # per update step), with the same bits as its per-tensor loop
            "optimizer_kwargs": {"eps": 1e-5, "foreach": True},
        },
        tensorboard_log=str(out / "tb") if cfg.tensorboard else None,
        seed=cfg.seed,
        device=device,
        verbose=cfg.verbose,
    )


def _warm_start(
    model: SharedPPO, cfg: TrainConfig, copies: list[Scenario], history: History
) -> None:
    """Imitation before PPO and the critic-only start (both off by default)."""
    assert isinstance(model.policy, MappoPolicy)
    start = time.perf_counter()
    if cfg.imitation_steps:
        loss = warm_start(model.policy, copies, cfg.options, cfg.imitation_steps, cfg.seed,
                          rounds=cfg.imitation_rounds)  # fmt: skip
        history["imitation"] = [
            {
                "steps": cfg.imitation_steps,
                "rounds": cfg.imitation_rounds,
                "loss": loss,
                "wall_s": round(time.perf_counter() - start, 1),
            }
        ]
    if cfg.critic_warmup:
        freeze_actor(model.policy, True)


def _learn(model: SharedPPO, cfg: TrainConfig, out: Path, history: History) -> tuple[float, bool]:
    """Train up to ``cfg.timesteps``; ``(wall s of this session, interrupted by Ctrl-C)``."""
    remaining = max(0, cfg.timesteps - int(model.num_timesteps))
    model.update_threads = cfg.update_threads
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
    model: SharedPPO,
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
        "device": str(model.device),
        "timesteps": int(model.num_timesteps),
        "wall_s": round(wall, 1),
        "interrupted": interrupted,
        "slots": slots,
        "options": _options_dict(cfg.options),
        "hyperparameters": {
            k: v for k, v in asdict(cfg).items() if k not in ("options", "out", "resume")
        }
        | {"ent_coef": cfg.entropy},
        "evaluation": final,
    }


def train(config: TrainConfig) -> TrainResult:
    """Train a shared policy; see the module docstring for what is written where.

    Raises
    ------
    planner.model.errors.InputError
        Unknown scenario or critic, non-positive timesteps, resume without a checkpoint,
        ``cuda`` where torch sees no GPU (before anything is written).
    """
    cfg = config
    _check(cfg)
    device = resolve_device(cfg.device)
    copies = scenario_copies(cfg.scenario)
    th.set_num_threads(1)
    # torch.distributions checks every distribution's arguments by default: a tenth of a
    # rollout step here, for parameters the networks produce (finite by construction).
    th.distributions.Distribution.set_default_validate_args(False)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    venv = DroneVecEnv(copies, cfg.options, seed=cfg.seed)
    if cfg.resume:
        run = resume(out, venv, device)
        env, model, history = run.env, run.model, run.history
        prior_wall, commands = run.prior_wall_s, run.commands
    else:
        env = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=cfg.gamma)
        model = _new_model(cfg, env, out, device)
        history, commands = new_history(), []
        start = time.perf_counter()
        _warm_start(model, cfg, copies, history)
        prior_wall = time.perf_counter() - start  # the imitation counts in the wall time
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
