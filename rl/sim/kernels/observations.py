"""Compiled observations (the feature layout is documented in :mod:`rl.sim.observations`).

:func:`local_obs` writes every drone's local observation into a float32 buffer in one call,
:func:`global_state` the padded global state. Features are computed in float64 and rounded
to float32 on store, the same arithmetic as the numpy formulation they replaced. ``par``
(float64) and ``ipar`` (int64) are the parameter vectors of :mod:`rl.sim.kernels.params`,
the same ones the step kernel reads.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rl.sim.kernels.geometry import rays_from
from rl.sim.kernels.params import (
    BATTERY_STEPS,
    DT_MIN,
    FLYING,
    HORIZON_MIN,
    K_CUST,
    LOAD_STEPS,
    LOADING,
    LOST,
    M_DRONES,
    MAX_CUST,
    MAX_DRONES,
    MAX_FLIGHT_MIN,
    MAX_STEPS,
    RAY_KM,
    READY,
    SCALE_KM,
    START_MIN,
    STEP_KM,
)
from rl.sim.kernels.step import remaining, values

#: Features per block of the local observation (self, truck, each customer, each drone) and
#: of the global state (each drone, each customer, the tail); :mod:`rl.sim.observations`
#: documents them and sizes the buffers from them.
SELF, TRUCK, PER_CUSTOMER, PER_DRONE = 9, 4, 9, 6
#: Other drones' offsets are observed in units of this many km (clipped to [-1, 1]).
DRONE_OFFSET_KM = 0.5
DRONE_STATE, CUSTOMER_STATE, GLOBAL_EXTRA = 7, 4, 2
SELF_TRUCK = SELF + TRUCK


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


@njit(cache=True, inline="always")
def _self_and_truck(
    out: np.ndarray,
    rows: np.ndarray,
    t: int,
    par: np.ndarray,
    ipar: np.ndarray,
    vel: np.ndarray,
    battery: np.ndarray,
    carrying: np.ndarray,
    status: np.ndarray,
    load_left: np.ndarray,
    g: np.ndarray,
    w: np.ndarray,
    rem: np.ndarray,
) -> None:
    """Features 0-12 of every row but 8: the drone's own state, then the way to the truck."""
    c = g.shape[1] - 1  # the truck's column
    dt, mf = par[DT_MIN], par[MAX_FLIGHT_MIN]
    speed = par[STEP_KM] / dt
    for r in range(rows.shape[0]):
        i = rows[r]
        st = status[i]
        out[r, 0] = (st != LOST and rem[i]) or st == FLYING
        out[r, 1] = battery[i] / ipar[BATTERY_STEPS]
        out[r, 2] = carrying[i]
        out[r, 3] = st != FLYING and st != LOST
        out[r, 4] = load_left[i] / max(ipar[LOAD_STEPS], 1) if st == LOADING else 0.0
        out[r, 5] = t / ipar[MAX_STEPS]
        out[r, 6], out[r, 7] = vel[i, 0] / speed, vel[i, 1] / speed
        out[r, 9], out[r, 10] = w[i, c, 0], w[i, c, 1]
        out[r, 11] = _squash(g[i, c], 1.0)
        out[r, 12] = _clip1((battery[i] * dt - g[i, c] / speed) / mf)


@njit(cache=True, inline="always")
def _customers(
    out: np.ndarray,
    rows: np.ndarray,
    vals: np.ndarray,
    par: np.ndarray,
    ipar: np.ndarray,
    pos: np.ndarray,
    battery: np.ndarray,
    carrying: np.ndarray,
    status: np.ndarray,
    served: np.ndarray,
    g: np.ndarray,
    w: np.ndarray,
    customers: np.ndarray,
    allowed: np.ndarray,
    back: np.ndarray,
) -> None:
    """Every row's ``K`` nearest open customers by geodesic distance.

    Also feature 8, the fraction of the drone's customers still open, counted on the way.
    """
    n, c = pos.shape[0], customers.shape[0]
    dt, mf = par[DT_MIN], par[MAX_FLIGHT_MIN]
    speed = par[STEP_KM] / dt
    seekers = np.zeros(n, dtype=np.bool_)
    for j in range(n):
        seekers[j] = carrying[j] and (status[j] == READY or status[j] == FLYING)
    gc, idx = np.empty(c), np.empty(ipar[K_CUST], dtype=np.int64)
    for r in range(rows.shape[0]):
        i = rows[r]
        n_open, n_allowed = 0, 0
        for k in range(c):
            n_allowed += allowed[i, k]
            op = allowed[i, k] and not served[k]
            n_open += op
            gc[k] = g[i, k] if op else np.inf
        out[r, 8] = n_open / max(n_allowed, 1)
        bat_min = battery[i] * dt
        for s in range(_nearest(gc, idx)):
            k = idx[s]
            gk = gc[k]
            if not math.isfinite(gk):
                continue
            rx, ry = customers[k, 0] - pos[i, 0], customers[k, 1] - pos[i, 1]
            rn = max(math.hypot(rx, ry), 1e-9)
            closer = 0
            for j in range(n):
                closer += j != i and seekers[j] and allowed[j, k] and g[j, k] < gk
            b = SELF_TRUCK + PER_CUSTOMER * s
            out[r, b], out[r, b + 1], out[r, b + 2] = 1.0, w[i, k, 0], w[i, k, 1]
            out[r, b + 3], out[r, b + 4] = rx / rn, ry / rn
            out[r, b + 5] = _squash(gk, 1.0)
            out[r, b + 6] = _clip1((bat_min - (gk + back[k]) / speed) / mf)
            out[r, b + 7] = vals[k] / 10.0
            out[r, b + 8] = closer / max(n - 1, 1)


@njit(cache=True, inline="always")
def _drones(
    out: np.ndarray,
    rows: np.ndarray,
    par: np.ndarray,
    ipar: np.ndarray,
    pos: np.ndarray,
    vel: np.ndarray,
    status: np.ndarray,
) -> None:
    """Every row's ``M`` nearest other airborne drones."""
    n, md = pos.shape[0], ipar[M_DRONES]
    if n <= 1 or md <= 0:
        return
    speed = par[STEP_KM] / par[DT_MIN]
    base = SELF_TRUCK + PER_CUSTOMER * ipar[K_CUST]
    dd, d2, jdx = np.empty(n), np.empty(n), np.empty(md, dtype=np.int64)
    for r in range(rows.shape[0]):
        i = rows[r]
        for j in range(n):
            ox, oy = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1]
            d2[j] = ox * ox + oy * oy if status[j] == FLYING and j != i else np.inf
        # Only drones within a hair of the M-th smallest squared distance can be among the M
        # nearest by (exact, slow) hypot: the others get inf, the selection is unchanged.
        m = _nearest(d2, jdx)
        cut = d2[jdx[m - 1]] * (1.0 + 1e-6) + 1e-18 if m == md else np.inf
        for j in range(n):
            if d2[j] <= cut and d2[j] < np.inf:
                dd[j] = math.hypot(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])
            else:
                dd[j] = np.inf
        for s in range(min(_nearest(dd, jdx), n - 1)):
            j = jdx[s]
            if not math.isfinite(dd[j]):
                continue
            b = base + PER_DRONE * s
            out[r, b] = 1.0
            out[r, b + 1] = _clip1((pos[j, 0] - pos[i, 0]) / DRONE_OFFSET_KM)
            out[r, b + 2] = _clip1((pos[j, 1] - pos[i, 1]) / DRONE_OFFSET_KM)
            out[r, b + 3] = _squash(dd[j], 0.2)
            out[r, b + 4] = (vel[j, 0] - vel[i, 0]) / speed
            out[r, b + 5] = (vel[j, 1] - vel[i, 1]) / speed


@njit(cache=True, inline="always")
def _sensors_and_mask(
    out: np.ndarray,
    rows: np.ndarray,
    par: np.ndarray,
    pos: np.ndarray,
    status: np.ndarray,
    move_ok: np.ndarray,
    ray_dirs: np.ndarray,
    edge_start: np.ndarray,
    edge_vec: np.ndarray,
    edge_box: np.ndarray,
) -> None:
    """Every row's obstacle range sensors, then its action mask (the last features)."""
    nr, ray_km = ray_dirs.shape[0], par[RAY_KM]
    hits, near = np.empty(nr), np.empty(edge_start.shape[0], dtype=np.int64)
    o_mask = out.shape[1] - move_ok.shape[1]
    o_rays = o_mask - nr
    for r in range(rows.shape[0]):
        i = rows[r]
        rays_from(
            pos[i, 0], pos[i, 1], ray_dirs, edge_start, edge_vec, edge_box, ray_km, hits, near
        )
        for q in range(nr):
            out[r, o_rays + q] = hits[q] / ray_km
        moving = (status[i] == READY) | (status[i] == FLYING)
        for a in range(move_ok.shape[1]):
            out[r, o_mask + a] = move_ok[i, a] and (a == 0 or moving)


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

    One pass over the rows per block of features, each block its own (inlined) function:
    numba counts references to every array a function receives, so helpers called once per
    row cost more than the features of a small stop; once per block it is a few percent.
    """
    pos, vel, battery, carrying, status, load_left, served, g, w, move_ok = state
    customers, rewards, allowed, back = world
    out[:] = 0.0
    rem = remaining(allowed, served)
    _self_and_truck(out, rows, t, par, ipar, vel, battery, carrying, status, load_left, g, w, rem)
    vals = values(rewards, t, par)
    _customers(
        out, rows, vals, par, ipar, pos, battery, carrying, status, served, g, w, customers,
        allowed, back,
    )  # fmt: skip
    _drones(out, rows, par, ipar, pos, vel, status)
    _sensors_and_mask(out, rows, par, pos, status, move_ok, geo[0], geo[1], geo[2], geo[4])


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
        b = DRONE_STATE * i
        out[b] = st != LOST
        out[b + 1], out[b + 2] = (pos[i, 0] - truck[0]) / scale, (pos[i, 1] - truck[1]) / scale
        out[b + 3] = battery[i] / ipar[BATTERY_STEPS]
        out[b + 4] = carrying[i]
        out[b + 5] = st != FLYING and st != LOST
        out[b + 6] = load_left[i] / max(ipar[LOAD_STEPS], 1) if st == LOADING else 0.0
    clock = par[START_MIN] + t * par[DT_MIN]
    decay = max(0.0, 1.0 - clock / par[HORIZON_MIN])
    base, slot, n_open = DRONE_STATE * ipar[MAX_DRONES], 0, 0
    for k in range(c):
        if served[k]:
            continue
        n_open += 1
        if slot < ipar[MAX_CUST]:
            b = base + CUSTOMER_STATE * slot
            out[b] = 1.0
            out[b + 1] = (customers[k, 0] - truck[0]) / scale
            out[b + 2] = (customers[k, 1] - truck[1]) / scale
            out[b + 3] = rewards[k] * decay / 10.0
            slot += 1
    e = base + CUSTOMER_STATE * ipar[MAX_CUST]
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
