"""Checkpoints of an off-policy run: one file, written atomically, read back on resume.

``OUT/checkpoint/offpolicy.pt`` holds the loss module's state (actor, critic(s) and their
target copies), both optimizers, the exploration noise level, the replay buffer (unless
``checkpoint_buffer`` is off), the step counters, wall time and commands so far, and every
random generator (torch, the warm-up sampler and each env copy's layout generator). It is
written to a temporary file that then replaces the old one (``os.replace``), so a run
killed while saving keeps its previous checkpoint.

A resumed run starts fresh episodes from the saved layout generators (like the PPO path,
which resumes around a new VecEnv): the episodes in flight when the run stopped are not
continued.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

from planner.model.errors import InputError

CHECKPOINT_DIR = "checkpoint"
CHECKPOINT_FILE = "offpolicy.pt"


def checkpoint_path(out: Path) -> Path:
    """Where the run in ``out`` keeps its checkpoint."""
    return out / CHECKPOINT_DIR / CHECKPOINT_FILE


def save_checkpoint(out: Path, state: dict[str, Any]) -> Path:
    """Write ``state`` as the run's checkpoint (temp file + rename); returns its path."""
    path = checkpoint_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)
    return path


def load_checkpoint(out: Path, algo: str) -> dict[str, Any]:
    """The checkpoint of the run in ``out``.

    Raises
    ------
    planner.model.errors.InputError
        ``out`` has no checkpoint, or one of another algorithm.
    """
    path = checkpoint_path(out)
    if not path.exists():
        raise InputError("no checkpoint to resume from", field="resume", id=str(path.parent))
    state: dict[str, Any] = torch.load(path, map_location="cpu", weights_only=False)
    if state.get("algo") != algo:
        raise InputError(
            f"the checkpoint is of {state.get('algo')}, not {algo}", field="resume", id=str(path)
        )
    return state
