"""Observations: an agent-centric, fixed-size local view per drone and a padded global state.

Local observation of drone ``i`` (:func:`local_size` floats, all roughly in ``[-1, 1]``):

* self (9): active, battery fraction, carrying, parked at the truck, handling left, time
  fraction, velocity / speed (2), fraction of its customers still open;
* truck (4): unit direction of the first waypoint of the obstacle-aware shortest path,
  ``g / (g + 1 km)`` of its geodesic length ``g``, battery margin after flying it;
* the ``K`` nearest open customers by geodesic distance, 9 each: present, waypoint direction
  (2), straight-line unit direction (2), ``g / (g + 1)``, battery margin of going there and
  back, current (decayed) reward / 10, fraction of other drones with a parcel that are
  closer to it;
* the ``M`` nearest other airborne drones, 6 each: present, offset / 0.5 km (clipped, 2),
  ``d / (d + 0.2 km)``, relative velocity / speed (2);
* ``n_rays`` obstacle range sensors in the compass directions, distance / ``ray_km``;
* the action mask (1 = allowed), one per action.

Customer and drone counts only change how many slots are ``present``, so one policy flies any
number of drones and customers. The global state (centralised critic only) lists every drone
and customer relative to the truck, padded to ``max_drones`` / ``max_customers``.
"""

from __future__ import annotations

import numpy as np

from rl.config import EnvOptions
from rl.core import DIRECTIONS, FLYING, LOADING, LOST, READY, DroneSim

SELF, TRUCK, PER_CUSTOMER, PER_DRONE = 9, 4, 9, 6
DRONE_STATE, CUSTOMER_STATE, GLOBAL_EXTRA = 7, 4, 2
#: Global-state coordinates are divided by this (km).
GLOBAL_SCALE_KM = 3.0


def local_size(opt: EnvOptions) -> int:
    """Length of one drone's local observation."""
    return (
        SELF
        + TRUCK
        + PER_CUSTOMER * opt.k_customers
        + PER_DRONE * opt.m_drones
        + opt.n_rays
        + opt.n_actions
    )


def global_size(opt: EnvOptions) -> int:
    """Length of the global state."""
    return DRONE_STATE * opt.max_drones + CUSTOMER_STATE * opt.max_customers + GLOBAL_EXTRA


def _squash(d: np.ndarray, scale: float = 1.0) -> np.ndarray:
    fin = np.isfinite(d)
    df = np.where(fin, d, 0.0)
    return np.where(fin, df / (df + scale), 1.0)


def action_mask(sim: DroneSim) -> np.ndarray:
    """``(N, A)`` allowed actions: hover always; moves that do not enter an obstacle."""
    mask = sim.move_ok.copy()
    idle = ~((sim.status == READY) | (sim.status == FLYING))
    mask[idle, 1:] = False
    return mask


def local_obs(sim: DroneSim) -> np.ndarray:
    """``(N, local_size)`` float32 local observations."""
    opt, lay = sim.opt, sim.layout
    n, c, k, m = sim.n, sim.c, opt.k_customers, opt.m_drones
    spec = lay.drone
    speed = sim.step_km / opt.dt_min  # km per minute
    bat_min = sim.battery * opt.dt_min
    active = (sim.status != LOST) & sim.remaining() | (sim.status == FLYING)
    parked = (sim.status != FLYING) & (sim.status != LOST)
    open_ = lay.allowed & ~sim.served[None]
    n_allowed = np.maximum(lay.allowed.sum(axis=1), 1)
    g_truck = sim.G[:, c]
    out = [
        active[:, None],
        (sim.battery / sim.battery_steps)[:, None],
        sim.carrying[:, None],
        parked[:, None],
        np.where(sim.status == LOADING, sim.load_left / max(sim.load_steps, 1), 0.0)[:, None],
        np.full((n, 1), sim.t / lay.max_steps),
        sim.vel / speed,
        (open_.sum(axis=1) / n_allowed)[:, None],
        sim.W[:, c],
        _squash(g_truck)[:, None],
        np.clip((bat_min - g_truck / speed) / spec.max_flight_min, -1, 1)[:, None],
    ]
    # K nearest open customers.
    cust = np.zeros((n, k, PER_CUSTOMER))
    if c:
        gc = np.where(open_, sim.G[:, :c], np.inf)
        kk = min(k, c)
        idx = np.argsort(gc, axis=1, kind="stable")[:, :kk]
        g_sel = np.take_along_axis(gc, idx, axis=1)
        present = np.isfinite(g_sel)
        way = np.take_along_axis(sim.W[:, :c], idx[..., None], axis=1)
        rel = lay.customers[idx] - sim.pos[:, None]
        rel = rel / np.maximum(np.hypot(rel[..., 0], rel[..., 1]), 1e-9)[..., None]
        back = sim.geo.tt[idx, c]
        margin = (bat_min[:, None] - (g_sel + back) / speed) / spec.max_flight_min
        value = sim.values()[idx] / 10.0
        seekers = sim.carrying & ((sim.status == READY) | (sim.status == FLYING))
        g_all = sim.G[:, :c][:, idx]  # (j, i, kk): drone j's distance to i's k-th customer
        closer = (g_all < g_sel[None]) & seekers[:, None, None] & ~np.eye(n, dtype=bool)[..., None]
        frac = closer.sum(axis=0) / max(n - 1, 1)
        feats = np.stack(
            [
                np.ones_like(g_sel),
                way[..., 0],
                way[..., 1],
                rel[..., 0],
                rel[..., 1],
                _squash(g_sel),
                np.clip(margin, -1, 1),
                value,
                frac,
            ],
            axis=-1,
        )
        cust[:, :kk] = np.where(present[..., None], feats, 0.0)
    out.append(cust.reshape(n, -1))
    # M nearest airborne drones.
    drones = np.zeros((n, m, PER_DRONE))
    air = sim.status == FLYING
    if n > 1 and m > 0:
        off = sim.pos[None] - sim.pos[:, None]  # (i, j, 2) offset of j from i
        dd = np.hypot(off[..., 0], off[..., 1])
        dd = np.where(air[None] & ~np.eye(n, dtype=bool), dd, np.inf)
        mm = min(m, n - 1)
        jdx = np.argsort(dd, axis=1, kind="stable")[:, :mm]
        d_sel = np.take_along_axis(dd, jdx, axis=1)
        present = np.isfinite(d_sel)
        o_sel = np.take_along_axis(off, jdx[..., None], axis=1)
        rv = (sim.vel[jdx] - sim.vel[:, None]) / speed
        feats = np.concatenate(
            [
                np.ones((n, mm, 1)),
                np.clip(o_sel / 0.5, -1, 1),
                _squash(d_sel, 0.2)[..., None],
                rv,
            ],
            axis=-1,
        )
        drones[:, :mm] = np.where(present[..., None], feats, 0.0)
    out.append(drones.reshape(n, -1))
    ray_dirs = DIRECTIONS[1 : 1 + opt.n_rays]
    out.append(sim.obstacles.rays(sim.pos, ray_dirs, opt.ray_km) / opt.ray_km)
    out.append(action_mask(sim))
    return np.concatenate([np.asarray(x, dtype=np.float32) for x in out], axis=1)


def global_state(sim: DroneSim) -> np.ndarray:
    """``(global_size,)`` float32 padded global state (drones, customers, time)."""
    opt, lay = sim.opt, sim.layout
    nd = min(sim.n, opt.max_drones)
    drones = np.zeros((opt.max_drones, DRONE_STATE), dtype=np.float32)
    rel = (sim.pos[:nd] - lay.truck) / GLOBAL_SCALE_KM
    st = sim.status[:nd]
    drones[:nd] = np.column_stack(
        [
            st != LOST,
            rel,
            sim.battery[:nd] / sim.battery_steps,
            sim.carrying[:nd],
            (st != FLYING) & (st != LOST),
            np.where(st == LOADING, sim.load_left[:nd] / max(sim.load_steps, 1), 0.0),
        ]
    )
    custs = np.zeros((opt.max_customers, CUSTOMER_STATE), dtype=np.float32)
    open_idx = np.nonzero(~sim.served)[0][: opt.max_customers]
    if len(open_idx):
        custs[: len(open_idx)] = np.column_stack(
            [
                np.ones(len(open_idx)),
                (lay.customers[open_idx] - lay.truck) / GLOBAL_SCALE_KM,
                sim.values()[open_idx] / 10.0,
            ]
        )
    extra = np.array([sim.t / lay.max_steps, (~sim.served).mean() if sim.c else 0.0])
    return np.concatenate([drones.ravel(), custs.ravel(), extra]).astype(np.float32)
