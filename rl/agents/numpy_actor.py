"""The shared actor without torch: the same forward pass in numpy, for fast start-up.

Importing torch and stable-baselines3 costs about two seconds, more than a short solve
has: the hybrid planner under ``--time-limit 2`` would spend its whole budget loading.
The actor is small (LayerNorm, two tanh layers, a linear head, the action mask or the
Gaussian's log-std; with a pointer head, the weighted sum of the observation's waypoint
directions, turned by the pointer-turn head's turns and their closeness features of
:mod:`rl.agents.turns`), so its weights are exported once next to the policy
(``<name>.actor.npz``, written by :func:`export_actor` at the end of training and for every
shipped policy) and evaluated here in the order torch does it, but in float64, rounded to
float32 only at the end: float32 matrix products and transcendentals come out differently
in their last bits on different CPUs (OpenBLAS picks its kernels by CPU; the hybrid's plan
for a seed differed between an Intel and an AMD machine), and those bits decide where a
drone flies. In float64 they are far below float32's resolution, so the actions, and the
hybrid's plans, are the same on every x86-64 machine (with OpenBLAS forced to each of its
kernels on one machine, ``tests/rl/agents/test_numpy_actor.py``). A discrete actor
picks the arg-max of the masked logits; a continuous one flies the Gaussian mean clipped to
``[-1, 1]`` (as :class:`rl.agents.policy.SharedPolicy` does). ``tests/rl/agents/
test_numpy_actor.py`` checks that it gives the torch policy's actions on recorded
observations (equal for discrete, within 1e-5 for continuous; 1e-4 for the pointer head's
normalised heading, where float32 rounding of nearly cancelling directions is magnified).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rl.agents.files import read_sidecar, sidecar_options
from rl.agents.turns import TurnGeometry, turn_cos_sin_np, turn_features_np
from rl.sim.observations import CARRYING, PER_CUSTOMER, SELF, TRUCK

if TYPE_CHECKING:
    from rl.agents.policy import SharedPolicy

#: Masked logits, as in :mod:`rl.agents.policy`.
_NEG = np.float32(-1e8)
#: The pointer head's heading ``h`` becomes ``h / sqrt(|h|^2 + s^2)``: unit length (to 2e-4)
#: for a unit heading, and a smooth zero where the options' directions cancel (shared with
#: :func:`rl.agents.heads.pointer_mean`).
HEADING_SOFTNESS = 0.02
#: The turns (degrees, off the option's waypoint direction) a ``"pointer-turn"`` head scores:
#: the teacher's (:mod:`rl.training.teacher`), so that a clone can name the one it takes.
POINTER_TURNS_DEG = (0.0, 20.0, -20.0, 40.0, -40.0, 70.0, -70.0)
_KEYS = ("ln_w", "ln_b", "w1", "b1", "w2", "b2", "wa", "ba")
#: torch's LayerNorm epsilon as its float32 holds it.
_LN_EPS = np.float64(np.float32(1e-5))


def actor_file(policy_zip: str | Path) -> Path:
    """Where the exported actor of ``policy_zip`` lives (``x.zip`` -> ``x.actor.npz``)."""
    p = Path(policy_zip)
    return p.with_name(p.stem + ".actor.npz")


class NumpyActor:
    """A shared policy for inference: ``act(obs_batch) -> actions``, no torch needed.

    Same interface as :class:`rl.agents.policy.SharedPolicy` (``options``, ``meta``,
    ``local_dim``, ``seed``, ``act``).
    """

    def __init__(self, weights: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        self._w = {k: np.asarray(weights[k], dtype=np.float32).astype(np.float64) for k in _KEYS}
        self.local_dim = int(weights["local_dim"])
        self.n_actions = int(weights["n_actions"])
        self.use_mask = bool(weights["use_mask"])
        #: Customer slots the pointer head reads (0: a plain linear head).
        self.pointer_k = int(weights.get("pointer_k", 0))
        #: The turns the pointer head scores (empty: none).
        self.turns_deg = tuple(float(t) for t in np.atleast_1d(weights.get("turns_deg", [])))
        #: The turn geometry and its learned feature weights (None: turns from the MLP only).
        geo = weights.get("turn_geometry")
        self.geometry = None if geo is None or not len(geo) else TurnGeometry.from_tuple(geo)
        self.gap_weights = (np.asarray(weights["gap_weights"], dtype=np.float64)
                            if self.geometry is not None else None)  # fmt: skip
        #: Continuous actors carry their Gaussian's log-std; discrete ones do not.
        self.continuous = "log_std" in weights
        self._std = np.exp(np.asarray(weights.get("log_std", 0.0), dtype=np.float32))
        self.meta = meta
        self.options = sidecar_options(meta)
        self._rng = np.random.default_rng(0)

    def seed(self, seed: int) -> None:
        """Seed the sampler used by ``act(..., deterministic=False)``."""
        self._rng = np.random.default_rng(seed)

    def logits(self, obs_batch: np.ndarray) -> np.ndarray:
        """The head of ``(B, >= local_dim)`` observations: masked action logits (discrete) or
        the Gaussian means, unclipped (continuous)."""
        w = self._w
        x32 = np.asarray(obs_batch, dtype=np.float32).reshape(len(obs_batch), -1)
        x = x32[:, : self.local_dim].astype(np.float64)
        mean = x.mean(axis=1, keepdims=True)
        var = ((x - mean) ** 2).mean(axis=1, keepdims=True)
        h = (x - mean) / np.sqrt(var + _LN_EPS) * w["ln_w"] + w["ln_b"]
        h = np.tanh(h @ w["w1"].T + w["b1"])
        h = np.tanh(h @ w["w2"].T + w["b2"])
        logits = h @ w["wa"].T + w["ba"]
        if self.pointer_k:
            return pointer_mean_np(logits, x, self.pointer_k, self.turns_deg, self.geometry,
                                   self.gap_weights)  # fmt: skip
        if self.use_mask and not self.continuous:
            mask = x[:, self.local_dim - self.n_actions : self.local_dim] > 0.5
            logits = np.where(mask, logits, _NEG)
        return logits.astype(np.float32)

    def act(self, obs_batch: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """One action per row, deterministic or sampled, as SharedPolicy acts."""
        head = self.logits(obs_batch)
        rng = None if deterministic else self._rng
        if self.continuous:
            return gaussian_action(head, self._std, rng)
        return categorical_action(head, rng)


def pointer_mean_np(
    head: np.ndarray,
    obs: np.ndarray,
    k: int,
    turns_deg: tuple[float, ...] = (),
    geometry: TurnGeometry | None = None,
    gap_weights: np.ndarray | None = None,
) -> np.ndarray:
    """:func:`rl.agents.heads.pointer_mean` in numpy (in the dtype of ``head`` and ``obs``,
    float32 out): the softmax of the option
    scores (customer slots masked where absent or while not carrying) weighting hover, the
    truck's and the customer slots' waypoint directions, turned by the softmax of the turn
    scores, plus the residual; softly normalised and scaled by the weight not on hover."""
    b, n_turns, ft = len(obs), len(turns_deg), head.dtype.type
    soft = ft(HEADING_SOFTNESS)
    slots = obs[:, SELF + TRUCK : SELF + TRUCK + PER_CUSTOMER * k].reshape(b, k, PER_CUSTOMER)
    dirs = np.concatenate(
        [np.zeros((b, 1, 2), ft), obs[:, None, SELF : SELF + 2], slots[:, :, 1:3]], axis=1
    )
    carrying = obs[:, CARRYING : CARRYING + 1] > 0.5
    live = np.concatenate([np.ones((b, 2), bool), (slots[:, :, 0] > 0.5) & carrying], axis=1)
    weights = _softmax(np.where(live, head[:, : 2 + k], _NEG))
    heading = (weights[:, :, None] * dirs).sum(axis=1)
    if n_turns:
        turn_cos, turn_sin = turn_cos_sin_np(tuple(turns_deg), head.dtype.name)
        turns = head[:, 2 + k : 2 + k + n_turns]
        if geometry is not None and gap_weights is not None:
            unit = heading / np.sqrt((heading * heading).sum(axis=1, keepdims=True) + soft * soft)
            turns = turns + turn_features_np(obs, unit, k, turns_deg, geometry) @ gap_weights
        turn = _softmax(turns)
        cos = (turn * turn_cos).sum(axis=1, keepdims=True)
        sin = (turn * turn_sin).sum(axis=1, keepdims=True)
        hx, hy = heading[:, :1], heading[:, 1:]
        heading = np.concatenate([cos * hx - sin * hy, sin * hx + cos * hy], axis=1)
    heading = heading + head[:, 2 + k + n_turns :]
    norm = np.sqrt((heading * heading).sum(axis=1, keepdims=True) + soft * soft)
    return ((1.0 - weights[:, :1]) * heading / norm).astype(np.float32)


def _softmax(logits: np.ndarray) -> np.ndarray:
    e = np.exp(logits - logits.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


def gaussian_action(
    mean: np.ndarray, std: np.ndarray, rng: np.random.Generator | None
) -> np.ndarray:
    """The mean (``rng`` None) or a sample ``mean + std * N(0, 1)``, clipped to ``[-1, 1]``
    as SB3 clips it for the env. Shared with :mod:`rl.agents.policy`."""
    a = mean if rng is None else mean + std * rng.standard_normal(mean.shape)
    return np.clip(a, -1.0, 1.0).astype(np.float32)


def categorical_action(logits: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
    """The arg-max (``rng`` None) or a sample of the softmax of ``logits``, per row."""
    if rng is None:
        return logits.argmax(axis=1)
    p = np.exp(logits - logits.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    u = rng.random((len(p), 1))
    return np.minimum((p.cumsum(axis=1) < u).sum(axis=1), p.shape[1] - 1)


def load_actor(policy_zip: str | Path) -> NumpyActor | None:
    """The exported actor of ``policy_zip`` with its sidecar, or None when none was exported."""
    path = actor_file(policy_zip)
    if not path.exists():
        return None
    with np.load(path) as data:
        weights = {k: data[k] for k in data.files}
    return NumpyActor(weights, read_sidecar(policy_zip))


def export_actor(policy: SharedPolicy, policy_zip: str | Path) -> Path:
    """Write ``policy``'s actor weights next to ``policy_zip``; returns the file."""
    net = policy.policy
    mlp: Any = net.mlp_extractor.policy_net
    arrays: dict[str, Any] = {
        "ln_w": mlp[0].weight, "ln_b": mlp[0].bias, "w1": mlp[1].weight, "b1": mlp[1].bias,
        "w2": mlp[3].weight, "b2": mlp[3].bias, "wa": net.action_net.weight,
        "ba": net.action_net.bias,
    }  # fmt: skip
    out: dict[str, Any] = {
        k: v.detach().cpu().numpy().astype(np.float32) for k, v in arrays.items()
    }
    if net.continuous:
        out["log_std"] = net.log_std.detach().cpu().numpy().astype(np.float32)
    out |= {
        "local_dim": np.int64(net.local_dim),
        "n_actions": np.int64(net.n_actions),
        "use_mask": np.bool_(net.use_mask),
        "pointer_k": np.int64(net.k_customers if net.pointer else 0),
        "turns_deg": np.asarray(net.turns_deg if net.pointer else (), dtype=np.float32),
    }
    if net.pointer and net.turn_geometry is not None and net.gap_weights is not None:
        out["turn_geometry"] = np.asarray(net.turn_geometry.as_tuple(), dtype=np.float64)
        out["gap_weights"] = net.gap_weights.detach().cpu().numpy().astype(np.float32)
    target = actor_file(policy_zip)
    np.savez(target, **out)
    return target
