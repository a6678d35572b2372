"""Where trained policies live and what their sidecars say, without importing torch.

Both loaders (the torch policy and the numpy actor) read a policy's files through here.

A policy is ``NAME.zip`` (stable-baselines3) with its ``NAME.json`` sidecar and, when
exported, ``NAME.actor.npz`` (:mod:`rl.agents.numpy_actor`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from planner.model.errors import InputError
from rl.sim.config import EnvOptions, RewardConfig

POLICY_DIR = Path(__file__).resolve().parents[1] / "policies"
#: The default shipped policy: the first of these that exists.
DEFAULT_POLICIES = ("mixed", "mixed-8dir")


def policy_path(path: str | Path | None = None) -> Path:
    """The ``.zip`` of ``path`` (a file, or a run directory holding ``policy.zip``); the
    default shipped policy when ``path`` is None.

    Raises
    ------
    planner.model.errors.InputError
        When no such policy exists.
    """
    if path is None:
        found = [c for c in (POLICY_DIR / f"{n}.zip" for n in DEFAULT_POLICIES) if c.exists()]
        if not found:
            raise InputError("no shipped policy found", field="policy", id=str(POLICY_DIR))
        return found[0]
    p = Path(path)
    if p.is_dir():
        p = p / "policy.zip"
    if not p.exists():
        raise InputError("policy file does not exist", field="policy", id=str(p))
    return p


def read_sidecar(policy_zip: str | Path) -> dict[str, Any]:
    """The policy's ``NAME.json`` sidecar (how it was trained), or ``{}`` when there is none."""
    side = Path(policy_zip).with_suffix(".json")
    meta: dict[str, Any] = json.loads(side.read_text()) if side.exists() else {}
    return meta


def sidecar_options(meta: dict[str, Any]) -> EnvOptions:
    """The EnvOptions a policy was trained with.

    A sidecar without options, or without ``actions``, predates continuous actions: its
    policy flies the 8 compass directions that were the default then."""
    if "options" not in meta:
        return EnvOptions(actions="8dir")
    data = dict(meta["options"])
    data.setdefault("actions", "8dir")
    reward = RewardConfig(**data.pop("reward", {}))
    return EnvOptions(**data, reward=reward)
