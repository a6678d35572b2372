"""A trained MATD3 / MADDPG actor for evaluation: ``act(obs_batch) -> actions``, and its file.

The policy file ``NAME.pt`` holds the actor's weights and its sizes; the sidecar ``NAME.json``
(read through :mod:`rl.agents.files`, like the PPO policy's) says how it was trained and the
:class:`~rl.sim.config.EnvOptions` it flies with. :class:`DeterministicActor` is what
:class:`rl.agents.scripted.PolicyController` wraps for ``planner rl-eval``.
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import torch

from planner.model.errors import InputError
from rl.agents.files import read_sidecar, sidecar_options
from rl.offpolicy.nets import ActorNet
from rl.sim.config import EnvOptions

POLICY_FILE = "policy.pt"


class DeterministicActor:
    """The shared deterministic actor: one ``(2,)`` velocity command in ``[-1, 1]`` per row.

    ``obs_batch`` is ``(n_drones, obs_dim)``, any number of rows. The actor is deterministic;
    ``deterministic`` is accepted (and ignored) so it fits the PPO policy's call.
    """

    def __init__(
        self, net: ActorNet, options: EnvOptions, meta: dict[str, Any] | None = None
    ) -> None:
        self.net = net.eval()
        self.options = options
        self.meta = meta or {}
        self.obs_dim = net.obs_dim

    def act(self, obs_batch: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """``(n, 2)`` float32 actions for ``(n, obs_dim)`` observations."""
        obs = torch.as_tensor(np.asarray(obs_batch, dtype=np.float32).reshape(-1, self.obs_dim))
        device = next(self.net.parameters()).device
        with torch.no_grad():
            return self.net(obs.to(device)).cpu().numpy()


def save_actor(net: ActorNet, path: Path, algo: str) -> None:
    """Write the actor's weights and sizes to ``path`` (atomically: a temp file, then rename)."""
    blob = {
        "algo": algo,
        "obs_dim": net.obs_dim,
        "hidden": net.hidden,
        "state_dict": {k: v.detach().cpu() for k, v in net.state_dict().items()},
    }
    tmp = path.with_name(path.name + ".tmp")
    torch.save(blob, tmp)
    os.replace(tmp, path)


def load_offpolicy(path: str | Path) -> DeterministicActor:
    """Load a MATD3 / MADDPG policy: ``path`` is a ``.pt`` file or a run directory.

    Raises
    ------
    planner.model.errors.InputError
        When the file does not exist or is not an off-policy actor.
    """
    p = Path(path)
    if p.is_dir():
        p = p / POLICY_FILE
    if not p.exists():
        raise InputError("policy file does not exist", field="policy", id=str(p))
    try:
        blob = torch.load(p, map_location="cpu", weights_only=True)
        net = ActorNet(int(blob["obs_dim"]), int(blob["hidden"]))
        net.load_state_dict(blob["state_dict"])
    except (KeyError, RuntimeError, TypeError, ValueError, EOFError, pickle.UnpicklingError) as exc:
        raise InputError(f"not a MATD3/MADDPG actor ({exc})", field="policy", id=str(p)) from exc
    meta = read_sidecar(p)
    return DeterministicActor(net, sidecar_options(meta), meta)
