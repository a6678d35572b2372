"""The pointer heads of continuous actors: Gaussian means built from the observation's
waypoint directions (torch; :mod:`rl.agents.numpy_actor` mirrors them in numpy).

An actor's linear layer gives ``2 + K`` **option scores** (hover, the truck, the ``K``
customer slots of the observation), optionally ``T`` **turn scores** (the turns of
:data:`rl.agents.numpy_actor.POINTER_TURNS_DEG`) and a 2-d **residual**. The heading is the
softmax-weighted sum of the options' waypoint directions (hover: zero), rotated by the
softmax-weighted turn (the weighted sum of the rotation matrices), plus the residual; the
mean is that heading softly normalised and scaled by the weight not on hover. A confident
actor thus flies the exact shortest path at full speed, or the path turned by exactly one of
the turns, which is how the teacher (:mod:`rl.training.teacher`) keeps clear of other
drones. With a :class:`rl.agents.turns.TurnGeometry`, each turn's score also gets three
learned weights times that turn's closeness features (:mod:`rl.agents.turns`): how near the
turned step comes to the observed neighbours. Learned from the actor's latent alone, the
turn named the teacher's in 20-26 % of the steps the teacher turned (the clone then collided
7-8 times in 100 paper-m episodes, the teacher once).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import torch as th

from rl.agents.numpy_actor import HEADING_SOFTNESS
from rl.agents.turns import FAR_GAP, TurnGeometry, neighbour_block
from rl.sim.observations import CARRYING, PER_CUSTOMER, PER_DRONE, SELF, TRUCK, VELOCITY

_NEG = -1e8


def head_size(k: int, turns_deg: Sequence[float] = ()) -> int:
    """Outputs of a pointer head over ``k`` customer slots and ``turns_deg``."""
    return 2 + k + len(turns_deg) + 2


def option_scores(head: th.Tensor, obs: th.Tensor, k: int) -> th.Tensor:
    """The ``(B, 2 + k)`` option scores (hover, truck, customer slots), the customer slots
    set to ``-1e8`` where absent or while the drone carries no parcel (it cannot deliver
    then: only hover and the truck are options)."""
    present = obs[:, SELF + TRUCK : SELF + TRUCK + PER_CUSTOMER * k : PER_CUSTOMER] > 0.5
    present = present & (obs[:, CARRYING : CARRYING + 1] > 0.5)
    always = th.ones(present.shape[0], 2, dtype=th.bool, device=present.device)
    live = th.cat([always, present], dim=1)
    return th.where(live, head[:, : 2 + k], th.full_like(head[:, : 2 + k], _NEG))


@functools.lru_cache(maxsize=16)
def _cos_sin(
    turns_deg: tuple[float, ...], dtype: th.dtype, device: th.device
) -> tuple[th.Tensor, th.Tensor]:
    """The turns' cosines and sines, built once per dtype and device (the same bits as
    building them at every call, which took about a tenth of the head's time on a rollout
    step's 32 rows).

    Built outside inference mode: the first call often comes from a rollout step, which
    runs in it (:meth:`rl.agents.policy.MappoPolicy.sample_actions`), and an inference
    tensor cannot be saved for the update's backward pass. (The compiled head, on the CPU,
    does not use them; the torch head does: on a GPU, and in the imitation warm start.)
    """
    with th.inference_mode(False):
        angles = th.deg2rad(th.tensor(list(turns_deg), dtype=dtype, device=device))
        return th.cos(angles), th.sin(angles)


def turn_features(
    obs: th.Tensor, unit: th.Tensor, k: int, turns_deg: Sequence[float], geo: TurnGeometry
) -> th.Tensor:
    """:func:`rl.agents.turns.turn_features_np` in torch: ``(B, T, 3)``."""
    b, m, base = obs.shape[0], geo.m_drones, neighbour_block(k)
    cos, sin = (x[None, :] for x in _cos_sin(tuple(turns_deg), obs.dtype, obs.device))
    ux = (cos * unit[:, :1] - sin * unit[:, 1:]) * geo.step
    uy = (sin * unit[:, :1] + cos * unit[:, 1:]) * geo.step
    blk = obs[:, base : base + PER_DRONE * m].reshape(b, m, PER_DRONE)
    vx = (blk[:, :, 4] + obs[:, VELOCITY : VELOCITY + 1]) * geo.step
    vy = (blk[:, :, 5] + obs[:, VELOCITY + 1 : VELOCITY + 2]) * geo.step
    d0x, d0y = -blk[:, None, :, 1], -blk[:, None, :, 2]
    dvx, dvy = ux[:, :, None] - vx[:, None, :], uy[:, :, None] - vy[:, None, :]
    den = th.clamp(dvx * dvx + dvy * dvy, min=1e-12)
    t = th.clamp(-(d0x * dvx + d0y * dvy) / den, 0.0, 1.0)
    gx, gy = d0x + t * dvx, d0y + t * dvy
    gap = th.sqrt(gx * gx + gy * gy + 1e-12)
    gap = th.where(blk[:, None, :, 0] > 0.5, gap, th.full_like(gap, FAR_GAP)).min(dim=2).values
    near = 1.25 * geo.collision
    return th.stack([th.relu(1.0 - gap / near), th.sigmoid((near - gap) / (0.1 * geo.collision)),
                     th.relu(1.0 - gap / geo.proximity)], dim=-1)  # fmt: skip


def pointer_parts(
    head: th.Tensor,
    obs: th.Tensor,
    k: int,
    turns_deg: Sequence[float] = (),
    geometry: TurnGeometry | None = None,
    gap_weights: th.Tensor | None = None,
) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
    """The Gaussian mean (module docstring), the option scores and the turn scores (None
    without turns), from one pass over the head's outputs and the observation."""
    b, n_turns = obs.shape[0], len(turns_deg)
    slots = obs[:, SELF + TRUCK : SELF + TRUCK + PER_CUSTOMER * k].reshape(b, k, PER_CUSTOMER)
    dirs = th.cat([th.zeros_like(obs[:, None, :2]), obs[:, None, SELF : SELF + 2],
                   slots[:, :, 1:3]], dim=1)  # fmt: skip
    scores = option_scores(head, obs, k)
    weights = th.softmax(scores, dim=1)
    heading = (weights[:, :, None] * dirs).sum(dim=1)
    turns: th.Tensor | None = None
    if n_turns:
        turns = head[:, 2 + k : 2 + k + n_turns]
        if geometry is not None and gap_weights is not None:
            unit = heading / th.sqrt((heading * heading).sum(dim=1, keepdim=True)
                                     + HEADING_SOFTNESS**2)  # fmt: skip
            turns = turns + turn_features(obs, unit, k, turns_deg, geometry) @ gap_weights
        turn_cos, turn_sin = _cos_sin(tuple(turns_deg), head.dtype, head.device)
        turn = th.softmax(turns, dim=1)
        cos = (turn * turn_cos).sum(dim=1, keepdim=True)
        sin = (turn * turn_sin).sum(dim=1, keepdim=True)
        hx, hy = heading[:, :1], heading[:, 1:]
        heading = th.cat([cos * hx - sin * hy, sin * hx + cos * hy], dim=1)
    heading = heading + head[:, 2 + k + n_turns :]
    norm = th.sqrt((heading * heading).sum(dim=1, keepdim=True) + HEADING_SOFTNESS**2)
    return (1.0 - weights[:, :1]) * heading / norm, scores, turns


def pointer_mean(head: th.Tensor, obs: th.Tensor, k: int, *turns: Any) -> th.Tensor:
    """The Gaussian mean of :func:`pointer_parts` (``turns``: its ``turns_deg``, ``geometry``
    and ``gap_weights``, in that order)."""
    return pointer_parts(head, obs, k, *turns)[0]
