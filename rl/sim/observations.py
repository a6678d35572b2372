"""Observations: an agent-centric, fixed-size local view per drone and a padded global state.

Local observation of drone ``i`` (:func:`local_size` floats, all roughly in ``[-1, 1]``):

* self (9): active, battery fraction, carrying, parked at the truck, handling left, time
  fraction, velocity / speed (2), fraction of its customers still open;
* truck (4): unit direction of the first waypoint of the obstacle-aware shortest path,
  ``g / (g + 1 km)`` of its geodesic length ``g``, battery margin after flying it;
* the ``K`` nearest open customers by geodesic distance, 9 each: present, waypoint direction
  (2), straight-line unit direction (2), ``g / (g + 1)``, battery margin of going there and
  back, current (decayed) reward / 10, fraction of the other drones with a parcel that
  may serve it and are closer to it;
* the ``M`` nearest other airborne drones, 6 each: present, offset / 0.5 km (clipped, 2),
  ``d / (d + 0.2 km)``, relative velocity / speed (2);
* ``n_rays`` obstacle range sensors in the compass directions, distance / ``ray_km``;
* the action mask (1 = allowed), one per discrete action; continuous actions
  (``EnvOptions(actions="continuous")``) have no mask block, so their observation ends with
  the sensors (``EnvOptions.n_actions`` is 0 then).

With the defaults (K = 5, M = 4, 8 rays) that is 90 floats plus the mask: 99 for ``"8dir"``,
95 for ``"4dir"``, 90 for ``"continuous"``. A continuous policy steers with the waypoint
directions: flying the target's waypoint direction at full speed follows the exact
obstacle-avoiding shortest path.

Customer and drone counts only change how many slots are ``present``, so one policy flies any
number of drones and customers. The global state (centralised critic only) lists every drone
and customer relative to the truck, padded to ``max_drones`` / ``max_customers``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rl.sim.config import EnvOptions
from rl.sim.drone_sim import DIRECTIONS, FLYING, READY, DroneSim
from rl.sim.kernels import observations as kernels_obs
from rl.sim.kernels.dispatch import entry
from rl.sim.kernels.observations import (
    CUSTOMER_STATE,
    DRONE_OFFSET_KM,
    DRONE_STATE,
    GLOBAL_EXTRA,
    PER_CUSTOMER,
    PER_DRONE,
    SELF,
    TRUCK,
)
from rl.sim.kernels.params import GLOBAL_SCALE_KM

#: Index of the "carrying a parcel" feature in the local observation (the self block).
CARRYING = 2
#: Index of the drone's own velocity / speed (2 entries) in the self block.
VELOCITY = 6

__all__ = [
    "CARRYING",
    "CUSTOMER_STATE",
    "DRONE_OFFSET_KM",
    "DRONE_STATE",
    "GLOBAL_EXTRA",
    "GLOBAL_SCALE_KM",
    "PER_CUSTOMER",
    "PER_DRONE",
    "SELF",
    "TRUCK",
    "VELOCITY",
    "action_mask",
    "global_size",
    "global_state",
    "local_obs",
    "local_rows",
    "local_size",
    "slot_obs",
]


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


def _prepared(sim: DroneSim) -> tuple[Any, ...]:
    """The observation kernels' inputs for ``sim`` but the step (built once, kept on the sim).

    ``(par, ipar, state, world, geo, local size, global size)``: the scalar parameters are
    ``sim.params``, the vectors the step kernel reads; ``state`` holds ``sim``'s state arrays
    themselves, which the step updates in place.
    """
    if sim.obs_cache is None:
        opt = sim.opt
        state = (sim.pos, sim.vel, sim.battery, sim.carrying, sim.status, sim.load_left,
                 sim.served, sim.G, sim.W, sim.move_ok)  # fmt: skip
        back = np.ascontiguousarray(sim.geo.to_last[: sim.c])
        world = (sim.geo.targets[: sim.c], sim._rewards, sim._allowed, back)
        ray_dirs = np.ascontiguousarray(DIRECTIONS[1 : 1 + opt.n_rays], dtype=float)
        obs = sim.obstacles
        geo = (ray_dirs, obs.edge_start, obs.edge_vec, sim.geo.targets[sim.c], obs.edge_box)
        par, ipar = sim.params
        sim.obs_cache = (par, ipar, state, world, geo, local_size(opt), global_size(opt))
    return sim.obs_cache


def action_mask(sim: DroneSim) -> np.ndarray:
    """``(N, A)`` allowed actions: hover always; moves that do not enter an obstacle.

    ``(N, 0)`` for continuous actions.
    """
    mask = sim.move_ok.copy()
    idle = ~((sim.status == READY) | (sim.status == FLYING))
    mask[idle, 1:] = False
    return mask


def _call(sim: DroneSim, name: str, kernel: Any, args: tuple[Any, ...]) -> None:
    """Run observation ``kernel`` on ``args`` through its entry point resolved once per
    simulation (:func:`rl.sim.kernels.dispatch.entry`), or through numba's dispatcher when the
    output buffer is not a C-contiguous float32 array (its type would differ)."""
    out = args[0]
    if not (out.dtype == np.float32 and out.flags.c_contiguous):
        kernel(*args)
        return
    fns = sim.obs_entries
    fn = fns.get(name)
    if fn is None:
        fn = fns[name] = entry(kernel, args)
    fn(*args)


def local_obs(
    sim: DroneSim, out: np.ndarray | None = None, rows: np.ndarray | None = None
) -> np.ndarray:
    """``(N, local_size)`` float32 local observations (written into ``out`` when given).

    With ``rows`` (drone indices) only those drones' observations, in that order.
    """
    par, ipar, state, world, geo, n_local, _ = _prepared(sim)
    idx = sim.drone_index if rows is None else np.ascontiguousarray(rows, dtype=np.int64)
    if out is None:
        out = np.empty((len(idx), n_local), dtype=np.float32)
    if out.ndim == 2:
        _call(sim, "local", kernels_obs.local_obs, (out, idx, sim.t, par, ipar, state, world, geo))
    else:
        kernels_obs.local_obs(out, idx, sim.t, par, ipar, state, world, geo)
    return out


def local_rows(sim: DroneSim, rows: np.ndarray) -> np.ndarray:
    """:func:`local_obs` of drones ``rows`` (a C-contiguous int64 array) into a new buffer.

    The same kernel and so the same bits, called through its entry point with the argument
    tuple kept on ``sim``: the PettingZoo env calls it every step, where the checks and
    keyword handling of :func:`local_obs` cost about as much as a small stop's features.
    """
    call = sim.obs_entries.get("rows")
    if call is None:
        par, ipar, state, world, geo, n_local, _ = _prepared(sim)
        out = np.empty((len(rows), n_local), dtype=np.float32)
        fn = entry(kernels_obs.local_obs, (out, rows, sim.t, par, ipar, state, world, geo))

        def call(rows: np.ndarray, t: int) -> np.ndarray:  # holds no reference to sim
            out = np.empty((len(rows), n_local), dtype=np.float32)
            fn(out, rows, t, par, ipar, state, world, geo)
            return out

        sim.obs_entries["rows"] = call
    return call(rows, sim.t)  # type: ignore[no-any-return]


def global_state(sim: DroneSim, out: np.ndarray | None = None) -> np.ndarray:
    """``(global_size,)`` float32 padded global state (drones, customers, time)."""
    par, ipar, state, world, geo, _, n_global = _prepared(sim)
    if out is None:
        out = np.empty(n_global, dtype=np.float32)
    if out.ndim == 1:
        _call(sim, "global", kernels_obs.global_state, (out, sim.t, par, ipar, state, world, geo))
    else:
        kernels_obs.global_state(out, sim.t, par, ipar, state, world, geo)
    return out


def slot_obs(sim: DroneSim, out: np.ndarray) -> np.ndarray:
    """Training slot rows ``[local | global]``, ``(N, local_size + global_size)``, into ``out``."""
    par, ipar, state, world, geo, n_local, _ = _prepared(sim)
    if out.ndim == 2:
        _call(
            sim, "slot", kernels_obs.slot_obs, (out, n_local, sim.t, par, ipar, state, world, geo)
        )
    else:
        kernels_obs.slot_obs(out, n_local, sim.t, par, ipar, state, world, geo)
    return out
