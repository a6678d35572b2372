"""A small MATD3 / MADDPG configuration the tests train with (a few hundred agent-steps)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rl.offpolicy.config import OffPolicyConfig


def tiny_config(tmp_path: Path, algo: str = "matd3", **kw: Any) -> OffPolicyConfig:
    """paper-s, 320 agent-steps (10 vector steps of 8 copies x 4 drones), small nets."""
    base: dict[str, Any] = {
        "algo": algo,
        "scenario": "paper-s",
        "timesteps": 320,
        "seed": 0,
        "copies_factor": 1,
        "out": str(tmp_path / algo),
        "buffer_size": 1_000,
        "batch_size": 16,
        "learning_starts": 64,
        "hidden": 32,
        "critic_hidden": 32,
        "noise_decay_steps": 1_000,
        "checkpoint_every": 0,
        "curve_every": 32,
        "final_eval_episodes": 0,
        "progress_bar": False,
    }
    base.update(kw)
    return OffPolicyConfig(**base)
