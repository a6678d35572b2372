"""Compiled observations (the feature layout is documented in :mod:`rl.sim.observations`).

:func:`local_obs` writes every drone's local observation into a float32 buffer in one call,
:func:`global_state` the padded global state. Features are computed in float64 and rounded
to float32 on store, the same arithmetic as the numpy formulation they replaced.

Parameter vectors (built once per simulation by :func:`rl.sim.observations.obs_params`):

``par`` (float64)
    step_km, dt_min, start_min, horizon_min, max_flight_min, ray_km, global scale (km).
``ipar`` (int64)
    battery_steps, load_steps, max_steps, k_customers, m_drones, n_rays, max_drones,
    max_customers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rl.sim.kernels.geometry import rays_from
from rl.sim.kernels.step import FLYING, LOADING, LOST, READY, remaining

STEP_KM, DT_MIN, START_MIN, HORIZON_MIN, MAX_FLIGHT, RAY_KM, SCALE_KM = range(7)
BATTERY_STEPS, LOAD_STEPS, MAX_STEPS, K_CUST, M_DRONES, N_RAYS, MAX_DRONES, MAX_CUST = range(8)


@njit(cache=True)
def _squash(d: float, scale: float) -> float:
    return d / (d + scale) if math.isfinite(d) else 1.0


@njit(cache=True)
def _clip1(x: float) -> float:
    return min(max(x, -1.0), 1.0)


@njit(cache=True)
def _nearest(d: np.ndarray, out: np.ndarray) -> int:
    """Indices of the ``len(out)`` smallest ``d`` (ties by index, like a stable argsort).

    One pass with insertion into the short sorted list; returns how many were filled.
    """
    m = 0
    if len(out) == 0:
        return 0
    for j in range(len(d)):
        if m == len(out) and not d[j] < d[out[m - 1]]:
            continue
        q = m if m < len(out) else m - 1
        while q > 0 and d[j] < d[out[q - 1]]:
            out[q] = out[q - 1]
            q -= 1
        out[q] = j
        m = min(m + 1, len(out))
    return m


@njit(cache=True)
def local_obs(
    out: np.ndarray,
    rows: np.ndarray,
    t: int,
    par: np.ndarray,
    ipar: np.ndarray,
    state: tuple,  # type: ignore[type-arg]
    world: tuple,  # type: ignore[type-arg]
    geo: tuple,  # type: ignore[type-arg]
) -> None:
    """Fill ``out[r]`` with the local observation of drone ``rows[r]``.

    ``state`` = (pos, vel, battery, carrying, status, load_left, served, g, w, move_ok),
    ``world`` = (customers, rewards, allowed, back), ``back[k]`` being the geodesic km from
    customer ``k`` back to the truck, and ``geo`` = (ray directions, obstacle edge starts,
    edge vectors, truck, edge boxes).
    """
    pos, vel, battery, carrying, status, load_left, served, g, w, move_ok = state
    customers, rewards, allowed, back = world
    ray_dirs, edge_start, edge_vec, _, edge_box = geo
    n, c = pos.shape[0], customers.shape[0]
    kc, md, nr = ipar[K_CUST], ipar[M_DRONES], ray_dirs.shape[0]
    dt, mf, ray_km = par[DT_MIN], par[MAX_FLIGHT], par[RAY_KM]
    speed = par[STEP_KM] / dt
    clock = par[START_MIN] + t * dt
    vals = rewards * max(0.0, 1.0 - clock / par[HORIZON_MIN])
    rem = remaining(allowed, served)
    seekers = np.zeros(n, dtype=np.bool_)
    for j in range(n):
        seekers[j] = carrying[j] and (status[j] == READY or status[j] == FLYING)
    out[:] = 0.0
    gc = np.empty(c)
    dd = np.empty(n)
    idx = np.empty(kc, dtype=np.int64)
    jdx = np.empty(md, dtype=np.int64)
    hits, near = np.empty(nr), np.empty(edge_start.shape[0], dtype=np.int64)
    o_mask = out.shape[1] - move_ok.shape[1]
    o_rays = o_mask - nr
    o_drones = 13 + 9 * kc
    for r in range(rows.shape[0]):
        i = rows[r]
        st = status[i]
        o = out[r]
        n_open, n_allowed = 0, 0
        for k in range(c):
            n_allowed += allowed[i, k]
            op = allowed[i, k] and not served[k]
            n_open += op
            gc[k] = g[i, k] if op else np.inf
        bat_min = battery[i] * dt
        # Self and truck.
        o[0] = (st != LOST and rem[i]) or st == FLYING
        o[1] = battery[i] / ipar[BATTERY_STEPS]
        o[2] = carrying[i]
        o[3] = st != FLYING and st != LOST
        o[4] = load_left[i] / max(ipar[LOAD_STEPS], 1) if st == LOADING else 0.0
        o[5] = t / ipar[MAX_STEPS]
        o[6], o[7] = vel[i, 0] / speed, vel[i, 1] / speed
        o[8] = n_open / max(n_allowed, 1)
        o[9], o[10] = w[i, c, 0], w[i, c, 1]
        o[11] = _squash(g[i, c], 1.0)
        o[12] = _clip1((bat_min - g[i, c] / speed) / mf)
        # K nearest open customers by geodesic distance.
        for s in range(_nearest(gc, idx)):
            k = idx[s]
            gk = gc[k]
            if not math.isfinite(gk):
                continue
            rx, ry = customers[k, 0] - pos[i, 0], customers[k, 1] - pos[i, 1]
            rn = max(math.hypot(rx, ry), 1e-9)
            closer = 0
            for j in range(n):
                closer += j != i and seekers[j] and g[j, k] < gk
            b = 13 + 9 * s
            o[b], o[b + 1], o[b + 2], o[b + 3], o[b + 4] = (
                1.0,
                w[i, k, 0],
                w[i, k, 1],
                rx / rn,
                ry / rn,
            )
            o[b + 5] = _squash(gk, 1.0)
            o[b + 6] = _clip1((bat_min - (gk + back[k]) / speed) / mf)
            o[b + 7] = vals[k] / 10.0
            o[b + 8] = closer / max(n - 1, 1)
        # M nearest other airborne drones.
        if n > 1 and md > 0:
            for j in range(n):
                ox, oy = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1]
                dd[j] = math.hypot(ox, oy) if status[j] == FLYING and j != i else np.inf
            for s in range(min(_nearest(dd, jdx), n - 1)):
                j = jdx[s]
                if not math.isfinite(dd[j]):
                    continue
                b = o_drones + 6 * s
                o[b] = 1.0
                o[b + 1] = _clip1((pos[j, 0] - pos[i, 0]) / 0.5)
                o[b + 2] = _clip1((pos[j, 1] - pos[i, 1]) / 0.5)
                o[b + 3] = _squash(dd[j], 0.2)
                o[b + 4] = (vel[j, 0] - vel[i, 0]) / speed
                o[b + 5] = (vel[j, 1] - vel[i, 1]) / speed
        # Obstacle range sensors and the action mask.
        rays_from(
            pos[i, 0], pos[i, 1], ray_dirs, edge_start, edge_vec, edge_box, ray_km, hits, near
        )
        for q in range(nr):
            o[o_rays + q] = hits[q] / ray_km
        moving = (st == READY) | (st == FLYING)
        for a in range(move_ok.shape[1]):
            o[o_mask + a] = move_ok[i, a] and (a == 0 or moving)


@njit(cache=True)
def global_state(
    out: np.ndarray,
    t: int,
    par: np.ndarray,
    ipar: np.ndarray,
    state: tuple,  # type: ignore[type-arg]
    world: tuple,  # type: ignore[type-arg]
    geo: tuple,  # type: ignore[type-arg]
) -> None:
    """Fill ``out (global_size,)``: drones, open customers (padded) and the time."""
    pos, _, battery, carrying, status, load_left, served = state[:7]
    customers, rewards = world[:2]
    truck = geo[3]
    n, c = pos.shape[0], customers.shape[0]
    scale = par[SCALE_KM]
    out[:] = 0.0
    for i in range(min(n, ipar[MAX_DRONES])):
        st = status[i]
        b = 7 * i
        out[b] = st != LOST
        out[b + 1], out[b + 2] = (pos[i, 0] - truck[0]) / scale, (pos[i, 1] - truck[1]) / scale
        out[b + 3] = battery[i] / ipar[BATTERY_STEPS]
        out[b + 4] = carrying[i]
        out[b + 5] = st != FLYING and st != LOST
        out[b + 6] = load_left[i] / max(ipar[LOAD_STEPS], 1) if st == LOADING else 0.0
    clock = par[START_MIN] + t * par[DT_MIN]
    decay = max(0.0, 1.0 - clock / par[HORIZON_MIN])
    base, slot, n_open = 7 * ipar[MAX_DRONES], 0, 0
    for k in range(c):
        if served[k]:
            continue
        n_open += 1
        if slot < ipar[MAX_CUST]:
            b = base + 4 * slot
            out[b] = 1.0
            out[b + 1] = (customers[k, 0] - truck[0]) / scale
            out[b + 2] = (customers[k, 1] - truck[1]) / scale
            out[b + 3] = rewards[k] * decay / 10.0
            slot += 1
    e = base + 4 * ipar[MAX_CUST]
    out[e] = t / ipar[MAX_STEPS]
    out[e + 1] = n_open / c if c else 0.0


@njit(cache=True)
def slot_obs(
    out: np.ndarray,
    n_local: int,
    t: int,
    par: np.ndarray,
    ipar: np.ndarray,
    state: tuple,  # type: ignore[type-arg]
    world: tuple,  # type: ignore[type-arg]
    geo: tuple,  # type: ignore[type-arg]
) -> None:
    """Fill the VecEnv's slot rows ``out (n, local + global)``: ``[local | global]`` each."""
    local_obs(out[:, :n_local], np.arange(out.shape[0]), t, par, ipar, state, world, geo)
    global_state(out[0, n_local:], t, par, ipar, state, world, geo)
    for i in range(1, out.shape[0]):
        out[i, n_local:] = out[0, n_local:]
