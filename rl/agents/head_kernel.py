"""The pointer heads as compiled kernels, forward and backward, for training on the CPU.

:func:`rl.agents.heads.pointer_parts` builds the head's Gaussian mean from about 90 small
torch operations on ``(B, T, M)`` tensors (rows by turns by neighbours). In PPO's rollouts
(32 rows) they are nearly all dispatch overhead, and in its update (1,024 rows) autograd
records and replays each of them: 0.58 ms per rollout pass and 3.7 ms per update pass
(forward and backward) on the 2-core machine of docs/benchmarks.md, where the linear head
costs next to nothing. Here one numba loop over the rows computes the same mean (in
float64, returned in the input's dtype; 0.06 ms and 1.1 ms), and the backward pass is
written out by hand from what the forward pass kept. :class:`rl.agents.policy.MappoPolicy`
uses it for float32 and float64 tensors on the CPU; on other devices, and for the imitation
loss (which also needs the option and turn scores), the torch functions of
:mod:`rl.agents.heads` remain the definition. ``tests/rl/agents/test_head_kernel.py``
checks the kernels against them (means to 1e-12 in float64, the gradients autograd gives
to 1e-9) and the backward pass against finite differences.

The backward pass follows torch's conventions at the kinks, so that it is the gradient
autograd would give: ``relu`` and the clamps pass gradient where their input is inside the
closed range, ``min`` over the neighbours sends it to the first smallest gap, absent
neighbours (and masked options) get none.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
import torch as th
from numba import njit

from rl.agents.heads import pointer_mean
from rl.agents.numpy_actor import HEADING_SOFTNESS, POINTER_TURNS_DEG
from rl.agents.turns import FAR_GAP, TurnGeometry, neighbour_block, turn_cos_sin_np
from rl.sim.observations import CARRYING, PER_CUSTOMER, PER_DRONE, SELF, TRUCK, VELOCITY

#: Observation layout the kernel reads: passed as arguments (numba freezes globals into its
#: on-disk cache, which a change in :mod:`rl.sim.observations` would not invalidate).
_LAYOUT = np.array([SELF, TRUCK, PER_CUSTOMER, CARRYING, PER_DRONE, VELOCITY], dtype=np.int64)


@njit(cache=True)
def _sigmoid(z: float) -> float:
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    e = math.exp(z)
    return e / (1.0 + e)


@njit(cache=True)
def _closest(o: Any, n: int, base: int, lay: Any, ux: float, uy: float, step: float) -> Any:
    """Closest approach to neighbour ``n`` of a step ``(ux, uy)``; every intermediate the
    backward pass needs: ``(gap squared, gx, gy, dvx, dvy, d0x, d0y, den, raw, tt)`` (the
    square root is taken for the closest neighbour only)."""
    pd, vel = lay[4], lay[5]
    vx = (o[base + pd * n + 4] + o[vel]) * step
    vy = (o[base + pd * n + 5] + o[vel + 1]) * step
    d0x, d0y = -o[base + pd * n + 1], -o[base + pd * n + 2]
    dvx, dvy = ux - vx, uy - vy
    den = max(dvx * dvx + dvy * dvy, 1e-12)
    raw = -(d0x * dvx + d0y * dvy) / den
    tt = min(max(raw, 0.0), 1.0)
    gx, gy = d0x + tt * dvx, d0y + tt * dvy
    return gx * gx + gy * gy + 1e-12, gx, gy, dvx, dvy, d0x, d0y, den, raw, tt


@njit(cache=True)
def _closest_backward(
    o: Any, n: int, base: int, lay: Any, ux: float, uy: float, step: float, ggap: float
) -> tuple[float, float]:
    """Gradient of the gap to neighbour ``n`` with respect to the step ``(ux, uy)``."""
    gap2, gx, gy, dvx, dvy, d0x, d0y, den, raw, tt = _closest(o, n, base, lay, ux, uy, step)
    gap = math.sqrt(gap2)
    g_gx, g_gy = ggap * gx / gap, ggap * gy / gap
    g_dvx, g_dvy = g_gx * tt, g_gy * tt
    if 0.0 <= raw <= 1.0:
        g_tt = g_gx * dvx + g_gy * dvy
        g_dvx += g_tt / den * -d0x
        g_dvy += g_tt / den * -d0y
        if dvx * dvx + dvy * dvy >= 1e-12:
            g_den = -g_tt * raw / den
            g_dvx += g_den * 2.0 * dvx
            g_dvy += g_den * 2.0 * dvy
    return g_dvx, g_dvy


@njit(cache=True)
def _directions(o: Any, k: int, lay: Any, dx: Any, dy: Any, live: Any) -> None:
    """The options' waypoint directions (hover: zero) and which options are live."""
    self_, truck, pc, carrying = lay[0], lay[1], lay[2], lay[3]
    dx[0] = dy[0] = 0.0
    dx[1], dy[1] = o[self_], o[self_ + 1]
    live[0] = live[1] = True
    for j in range(2, 2 + k):
        c = self_ + truck + pc * (j - 2)
        dx[j], dy[j] = o[c + 1], o[c + 2]
        live[j] = o[carrying] > 0.5 and o[c] > 0.5


# nogil: PPO's update runs the actor's pass beside the critic's (rl.training.ppo)
@njit(cache=True, nogil=True)
def _forward_rows(
    head: Any, obs: Any, k: int, lay: Any, cos: Any, sin: Any, geo: Any, gap_w: Any,
    use_geo: bool, mean: Any, w: Any, q: Any, best: Any, sharp_f: Any, nearest: Any,
) -> None:  # fmt: skip
    """Fill ``mean`` and what the backward pass reads: the option weights ``w``, the turn
    weights ``q``, each turn's smallest gap ``best``, its sigmoid feature ``sharp_f`` and
    its closest neighbour ``nearest`` (-1: none)."""
    n_opt, n_turns, pd = 2 + k, len(cos), lay[4]
    m, step, collision, proximity, soft = int(geo[0]), geo[1], geo[2], geo[3], geo[4]
    far = geo[5]
    base = lay[0] + lay[1] + lay[2] * k
    near, sharp = 1.25 * collision, 0.1 * collision
    live = np.empty(n_opt, dtype=np.bool_)
    dx, dy, r = np.empty(n_opt), np.empty(n_opt), np.empty(n_turns)
    for b in range(head.shape[0]):
        h, o = head[b], obs[b]
        _directions(o, k, lay, dx, dy, live)
        top = -np.inf
        for j in range(n_opt):
            if live[j]:
                top = max(top, h[j])
        total = 0.0
        for j in range(n_opt):  # masked options: exp(-1e8 - top) is exactly 0
            w[b, j] = math.exp(h[j] - top) if live[j] else 0.0
            total += w[b, j]
        hx = hy = 0.0
        for j in range(n_opt):
            w[b, j] /= total
            hx += w[b, j] * dx[j]
            hy += w[b, j] * dy[j]
        mh = math.sqrt(hx * hx + hy * hy + soft * soft)
        ux, uy = hx / mh, hy / mh
        top = -np.inf
        for t in range(n_turns):
            r[t] = h[n_opt + t]
            if use_geo:
                sx = (cos[t] * ux - sin[t] * uy) * step
                sy = (sin[t] * ux + cos[t] * uy) * step
                gap2, nearest[b, t] = far * far, -1
                for n in range(m):
                    if o[base + pd * n] > 0.5:
                        g2 = _closest(o, n, base, lay, sx, sy, step)[0]
                        if g2 < gap2:
                            gap2, nearest[b, t] = g2, n
                best[b, t] = math.sqrt(gap2)
                sharp_f[b, t] = _sigmoid((near - best[b, t]) / sharp)
                r[t] += (max(0.0, 1.0 - best[b, t] / near) * gap_w[0]
                         + sharp_f[b, t] * gap_w[1]
                         + max(0.0, 1.0 - best[b, t] / proximity) * gap_w[2])  # fmt: skip
            top = max(top, r[t])
        total = 0.0
        for t in range(n_turns):
            q[b, t] = math.exp(r[t] - top)
            total += q[b, t]
        ct, st = (1.0, 0.0) if n_turns == 0 else (0.0, 0.0)
        for t in range(n_turns):
            q[b, t] /= total
            ct += q[b, t] * cos[t]
            st += q[b, t] * sin[t]
        ax = ct * hx - st * hy + h[n_opt + n_turns]
        ay = st * hx + ct * hy + h[n_opt + n_turns + 1]
        norm = math.sqrt(ax * ax + ay * ay + soft * soft)
        mean[b, 0] = (1.0 - w[b, 0]) * ax / norm
        mean[b, 1] = (1.0 - w[b, 0]) * ay / norm


@njit(cache=True, nogil=True)
def _backward_rows(
    head: Any, obs: Any, k: int, lay: Any, cos: Any, sin: Any, geo: Any, gap_w: Any,
    use_geo: bool, grad_mean: Any, w: Any, q: Any, best: Any, sharp_f: Any, nearest: Any,
    grad_head: Any, grad_gap_w: Any,
) -> None:  # fmt: skip
    """Fill ``grad_head`` and add to ``grad_gap_w`` from what :func:`_forward_rows` kept."""
    n_opt, n_turns = 2 + k, len(cos)
    step, collision, proximity, soft = geo[1], geo[2], geo[3], geo[4]
    base = lay[0] + lay[1] + lay[2] * k
    near, sharp = 1.25 * collision, 0.1 * collision
    live = np.empty(n_opt, dtype=np.bool_)
    dx, dy = np.empty(n_opt), np.empty(n_opt)
    for b in range(head.shape[0]):
        h, o = head[b], obs[b]
        _directions(o, k, lay, dx, dy, live)
        hx = hy = 0.0
        for j in range(n_opt):
            hx += w[b, j] * dx[j]
            hy += w[b, j] * dy[j]
        mh = math.sqrt(hx * hx + hy * hy + soft * soft)
        ux, uy = hx / mh, hy / mh
        ct, st = (1.0, 0.0) if n_turns == 0 else (0.0, 0.0)
        for t in range(n_turns):
            ct += q[b, t] * cos[t]
            st += q[b, t] * sin[t]
        ax = ct * hx - st * hy + h[n_opt + n_turns]
        ay = st * hx + ct * hy + h[n_opt + n_turns + 1]
        norm = math.sqrt(ax * ax + ay * ay + soft * soft)
        scale = 1.0 - w[b, 0]
        # mean = scale * a / |a|_soft
        gx_, gy_ = grad_mean[b, 0], grad_mean[b, 1]
        dot = ax * gx_ + ay * gy_
        g_w0 = -dot / norm
        gax = scale * (gx_ / norm - ax * dot / (norm * norm * norm))
        gay = scale * (gy_ / norm - ay * dot / (norm * norm * norm))
        grad_head[b, n_opt + n_turns], grad_head[b, n_opt + n_turns + 1] = gax, gay
        # a = rotation(ct, st) heading + residual; (ct, st) = the turn weights' cos and sin
        ghx, ghy = ct * gax + st * gay, -st * gax + ct * gay
        g_ct, g_st = gax * hx + gay * hy, -gax * hy + gay * hx
        qg = 0.0
        for t in range(n_turns):
            qg += q[b, t] * (g_ct * cos[t] + g_st * sin[t])
        gux = guy = 0.0
        for t in range(n_turns):
            gr = q[b, t] * (g_ct * cos[t] + g_st * sin[t] - qg)  # through the softmax
            grad_head[b, n_opt + t] = gr
            if not use_geo:
                continue
            f0 = max(0.0, 1.0 - best[b, t] / near)
            f2 = max(0.0, 1.0 - best[b, t] / proximity)
            grad_gap_w[0] += gr * f0
            grad_gap_w[1] += gr * sharp_f[b, t]
            grad_gap_w[2] += gr * f2
            ggap = -gr * gap_w[1] * sharp_f[b, t] * (1.0 - sharp_f[b, t]) / sharp
            if f0 > 0.0:
                ggap -= gr * gap_w[0] / near
            if f2 > 0.0:
                ggap -= gr * gap_w[2] / proximity
            if nearest[b, t] >= 0:  # the turned step, then the unit heading
                sx = (cos[t] * ux - sin[t] * uy) * step
                sy = (sin[t] * ux + cos[t] * uy) * step
                gsx, gsy = _closest_backward(o, nearest[b, t], base, lay, sx, sy, step, ggap)
                gux += step * (cos[t] * gsx + sin[t] * gsy)
                guy += step * (-sin[t] * gsx + cos[t] * gsy)
        dot = hx * gux + hy * guy
        ghx += gux / mh - hx * dot / (mh * mh * mh)
        ghy += guy / mh - hy * dot / (mh * mh * mh)
        # heading = sum of w_j d_j; then the option softmax (masked options get nothing)
        wg = 0.0
        for j in range(n_opt):
            wg += w[b, j] * (dx[j] * ghx + dy[j] * ghy + (g_w0 if j == 0 else 0.0))
        for j in range(n_opt):
            gw = dx[j] * ghx + dy[j] * ghy + (g_w0 if j == 0 else 0.0)
            grad_head[b, j] = w[b, j] * (gw - wg) if live[j] else 0.0


class _Spec(NamedTuple):
    """What the kernel needs besides the tensors (built once per head: :func:`_spec`)."""

    k: int
    cos: np.ndarray
    sin: np.ndarray
    #: ``(m_drones, step, collision, proximity, heading softness, the gap of an absent
    #: neighbour)``: arguments, not globals, which numba would freeze into its cache
    geo: np.ndarray
    use_geo: bool


@functools.lru_cache(maxsize=64)
def _spec(
    k: int, turns_deg: tuple[float, ...], geometry: TurnGeometry | None, use_geo: bool
) -> _Spec:
    cos, sin = turn_cos_sin_np(turns_deg, "float64")
    if use_geo and geometry is not None:
        geo = np.array([geometry.m_drones, geometry.step, geometry.collision,
                        geometry.proximity, HEADING_SOFTNESS, FAR_GAP])  # fmt: skip
    else:
        geo = np.array([0.0, 1.0, 1.0, 1.0, HEADING_SOFTNESS, FAR_GAP])
    return _Spec(k, cos, sin, geo, use_geo)


#: The gap weights of a head without turn features (never read by the kernel).
_NO_GAP_WEIGHTS = th.zeros(3, dtype=th.float64)


class _PointerHead(th.autograd.Function):
    """The kernels as an autograd function of the head's outputs and the gap weights."""

    @staticmethod
    def forward(  # type: ignore[override]
        ctx: Any, head: th.Tensor, obs: th.Tensor, gap_w: th.Tensor, spec: _Spec
    ) -> th.Tensor:
        h, o = head.detach().numpy(), obs.detach().numpy()
        b, n_turns = len(h), len(spec.cos)
        mean = np.empty((b, 2), dtype=h.dtype)
        kept = (np.empty((b, 2 + spec.k)), np.empty((b, n_turns)), np.empty((b, n_turns)),
                np.empty((b, n_turns)), np.empty((b, n_turns), dtype=np.int64))  # fmt: skip
        g = gap_w.detach().numpy().astype(np.float64)
        _forward_rows(h, o, spec.k, _LAYOUT, spec.cos, spec.sin, spec.geo, g, spec.use_geo,
                      mean, *kept)  # fmt: skip
        ctx.save_for_backward(head, obs)
        ctx.spec, ctx.kept, ctx.gap_w = spec, kept, g
        return th.from_numpy(mean)

    @staticmethod
    def backward(  # type: ignore[override]
        ctx: Any, grad_mean: th.Tensor
    ) -> tuple[th.Tensor, None, th.Tensor | None, None]:
        head, obs = ctx.saved_tensors
        spec: _Spec = ctx.spec
        h, o = head.detach().numpy(), obs.detach().numpy()
        grad_head, grad_gap_w = np.zeros_like(h), np.zeros(3)
        gm = grad_mean.detach().to(head.dtype).contiguous().numpy()
        w, q, best, sharp_f, nearest = ctx.kept
        _backward_rows(h, o, spec.k, _LAYOUT, spec.cos, spec.sin, spec.geo, ctx.gap_w,
                       spec.use_geo, gm, w, q, best, sharp_f, nearest, grad_head,
                       grad_gap_w)  # fmt: skip
        gw = th.from_numpy(grad_gap_w.astype(h.dtype)) if ctx.needs_input_grad[2] else None
        return th.from_numpy(grad_head), None, gw, None


def compiled_head_applies(head: th.Tensor) -> bool:
    """Whether :func:`pointer_mean_compiled` runs the kernel for ``head`` (float32 or float64
    on the CPU) rather than the torch functions."""
    return head.device.type == "cpu" and head.dtype in (th.float32, th.float64)


def pointer_mean_compiled(
    head: th.Tensor,
    obs: th.Tensor,
    k: int,
    turns_deg: Sequence[float] = (),
    geometry: TurnGeometry | None = None,
    gap_weights: th.Tensor | None = None,
) -> th.Tensor:
    """:func:`rl.agents.heads.pointer_mean` by the kernel, differentiable in ``head`` and
    ``gap_weights`` (not in ``obs``); falls back to the torch function where the kernel
    does not apply (:func:`compiled_head_applies`)."""
    if not compiled_head_applies(head):
        return pointer_mean(head, obs, k, turns_deg, geometry, gap_weights)
    turns = turns_deg if isinstance(turns_deg, tuple) else tuple(turns_deg)
    use_geo = geometry is not None and gap_weights is not None and len(turns) > 0
    if use_geo and geometry is not None:
        need = neighbour_block(k) + PER_DRONE * geometry.m_drones
        if obs.shape[1] < need:
            raise ValueError(f"observations of {obs.shape[1]} entries have no {need}")
    spec = _spec(k, turns, geometry, use_geo)
    gap_w = gap_weights if use_geo and gap_weights is not None else _NO_GAP_WEIGHTS
    # contiguous rows: one compiled version (the one make setup caches) for every caller
    rows = obs.to(head.dtype).contiguous()
    out: th.Tensor = _PointerHead.apply(head.contiguous(), rows, gap_w, spec)
    return out


def warm_up() -> None:
    """Compile the kernels (float32, forward and backward) into numba's on-disk cache now:
    about two seconds on a fresh install, which a first training step would otherwise pay."""
    width = neighbour_block(1) + PER_DRONE
    head = th.zeros(2, 2 + 1 + len(POINTER_TURNS_DEG) + 2, requires_grad=True)
    gap_w = th.zeros(3, requires_grad=True)
    geo = TurnGeometry(1, step=0.1, collision=0.05, proximity=0.2)
    mean = pointer_mean_compiled(head, th.zeros(2, width), 1, POINTER_TURNS_DEG, geo, gap_w)
    mean.sum().backward()  # type: ignore[no-untyped-call]
