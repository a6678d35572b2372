"""Checkpoints of a training run: saving one, and resuming a run from it.

``out/checkpoint/`` holds the model, the reward-normalisation statistics and
``state.json`` (step count and wall time so far). It is written periodically, on Ctrl-C
and at the end, so that ``resume`` continues exactly where the run stopped: the step count,
the wall time and the command history carry on, and so does the learning curve.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import torch as th
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from planner.model.errors import InputError
from rl.agents.policy import MappoPolicy
from rl.training.curves import History, load_history
from rl.training.ppo import SharedPPO

CHECKPOINT_DIR = "checkpoint"
#: The run's sidecar (written by :func:`rl.training.train.train`), read back on resume.
SIDECAR_FILE = "policy.json"


def save_checkpoint(model: SharedPPO, out: Path, wall_s: float | None = None) -> None:
    """Model, VecNormalize statistics and the step count under ``out/checkpoint``."""
    ck = out / CHECKPOINT_DIR
    ck.mkdir(parents=True, exist_ok=True)
    model.save(ck / "model.zip")
    env = model.get_env()
    if isinstance(env, VecNormalize):
        env.save(str(ck / "vecnormalize.pkl"))
    state: dict[str, float] = {"timesteps": int(model.num_timesteps)}
    if wall_s is not None:
        state["wall_s"] = round(wall_s, 1)
    (ck / "state.json").write_text(json.dumps(state))


@dataclass
class Resumed:
    """A run loaded back from its checkpoint."""

    env: VecNormalize
    model: SharedPPO
    history: History
    #: Wall time of the earlier sessions (s).
    prior_wall_s: float
    #: The commands of the earlier sessions, oldest first.
    commands: list[str]


def resume(out: Path, venv: VecEnv, device: th.device | str = "cpu") -> Resumed:
    """Load the run in ``out`` from its checkpoint, around a fresh ``venv``, on ``device``.

    Raises
    ------
    planner.model.errors.InputError
        ``out`` has no checkpoint.
    """
    ck = out / CHECKPOINT_DIR
    if not (ck / "model.zip").exists():
        raise InputError("no checkpoint to resume from", field="resume", id=str(ck))
    env = VecNormalize.load(str(ck / "vecnormalize.pkl"), venv)
    model = SharedPPO.load(
        ck / "model.zip", env=env, device=device, custom_objects={"policy_class": MappoPolicy}
    )
    state = json.loads((ck / "state.json").read_text())
    side = out / SIDECAR_FILE
    before = json.loads(side.read_text()) if side.exists() else {}
    prior_wall = float(state.get("wall_s", before.get("wall_s", 0.0)))
    commands = list(before.get("commands", [before["command"]] if "command" in before else []))
    return Resumed(env, model, load_history(out), prior_wall, commands)
