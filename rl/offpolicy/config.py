"""The configuration of an off-policy training run (MATD3 or MADDPG).

One frozen dataclass holds everything a run depends on; ``__post_init__`` checks every
range, so a bad value fails before any work starts (as an
:class:`~planner.model.errors.InputError`, which the CLI reports with exit status 2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from planner.model.errors import InputError
from rl.sim.config import EnvOptions
from rl.training.device import Device, check_device

Algo = Literal["matd3", "maddpg"]
ALGOS: tuple[str, ...] = ("matd3", "maddpg")
#: The scenarios a run may train on (the same as the PPO path's ``TRAIN_SCENARIOS``).
SCENARIOS: tuple[str, ...] = ("paper-s", "paper-m", "paper-l", "mixed")


def _continuous() -> EnvOptions:
    return EnvOptions(actions="continuous")  # type: ignore[arg-type]


def _positive(name: str, value: float) -> None:
    if not value > 0:
        raise InputError("must be > 0", field=name, id=str(value))


def _non_negative(name: str, value: float) -> None:
    if not value >= 0:
        raise InputError("must be >= 0", field=name, id=str(value))


def _unit(name: str, value: float) -> None:
    if not 0 < value <= 1:
        raise InputError("must be in (0, 1]", field=name, id=str(value))


@dataclass(frozen=True)
class OffPolicyConfig:
    """A MATD3 / MADDPG run; ``planner train --algo matd3|maddpg`` maps onto it.

    ``timesteps``, ``learning_starts``, ``noise_decay_steps``, ``eval_every``,
    ``checkpoint_every`` and ``curve_every`` count agent-steps (one drone of one env copy for
    one step, the unit of the PPO path). One vector step advances every env copy once, then
    ``updates_per_step`` gradient steps follow (the update-to-data ratio).
    """

    algo: Algo = "matd3"
    scenario: str = "paper-s"
    timesteps: int = 200_000
    seed: int = 0
    out: str = "runs/matd3"
    resume: bool = False
    device: Device = "cpu"
    #: How many times the PPO path's env copies are stepped together (paper-s: 4 x 8 copies
    #: = 128 agent-steps per vector step, hence per gradient step).
    copies_factor: int = 4
    buffer_size: int = 50_000
    batch_size: int = 128
    updates_per_step: int = 4
    learning_starts: int = 5_000
    actor_lr: float = 3e-4
    critic_lr: float = 1e-3
    gamma: float = 0.99
    tau: float = 0.005
    hidden: int = 64
    critic_hidden: int = 128
    #: Gaussian exploration noise on the actor's tanh output, annealed linearly.
    noise_init: float = 0.3
    noise_end: float = 0.05
    noise_decay_steps: int = 150_000
    #: MATD3 only: target policy smoothing and the actor's update delay.
    policy_noise: float = 0.2
    noise_clip: float = 0.5
    policy_delay: int = 2
    max_grad_norm: float = 1.0
    reward_scale: float = 1.0
    eval_every: int = 0
    eval_episodes: int = 20
    final_eval_episodes: int = 100
    checkpoint_every: int = 50_000
    checkpoint_buffer: bool = True
    curve_every: int = 5_000
    progress_bar: bool = True
    options: EnvOptions = field(default_factory=_continuous)

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise InputError(f"must be one of {', '.join(ALGOS)}", field="algo", id=self.algo)
        if self.scenario not in SCENARIOS:
            raise InputError(
                f"unknown scenario (choose {', '.join(SCENARIOS)})",
                field="scenario",
                id=self.scenario,
            )
        check_device(self.device)
        if self.options.actions != "continuous":
            raise InputError(
                "MATD3 / MADDPG fly continuous actions",
                field="options.actions",
                id=str(self.options.actions),
            )
        for name in ("timesteps", "copies_factor", "buffer_size", "batch_size", "hidden",
                     "critic_hidden", "policy_delay", "noise_decay_steps", "actor_lr",
                     "critic_lr", "reward_scale", "max_grad_norm"):  # fmt: skip
            _positive(name, getattr(self, name))
        for name in ("updates_per_step", "learning_starts", "noise_end", "policy_noise",
                     "noise_clip", "eval_every", "final_eval_episodes", "checkpoint_every",
                     "curve_every"):  # fmt: skip
            _non_negative(name, getattr(self, name))
        _positive("eval_episodes", self.eval_episodes)
        _unit("gamma", self.gamma)
        _unit("tau", self.tau)
        if self.noise_end > self.noise_init:
            raise InputError("must be <= noise_init", field="noise_end", id=str(self.noise_end))

    def command(self) -> str:
        """The ``planner train`` command line equivalent to this config."""
        return (
            f"planner train --algo {self.algo} --scenario {self.scenario} "
            f"--timesteps {self.timesteps} --seed {self.seed} --out {self.out} "
            f"--device {self.device}{self.options.task_flags()}"
            + (" --resume" if self.resume else "")
        )
