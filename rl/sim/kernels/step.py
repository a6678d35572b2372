"""The compiled drone-stop step (see :mod:`rl.sim.drone_sim` for the rules it implements).

:func:`step` advances every drone of one :class:`rl.sim.drone_sim.DroneSim` by one step in a single
call: handling, launch, motion, deliveries, docking, battery, proximity, the geodesic refresh
and the shaping reward. It mutates the simulation's state arrays in place and reports the
per-drone events (launch, delivery, docking, loss) that :class:`rl.sim.drone_sim.DroneSim` turns
into :class:`rl.sim.drone_sim.Sortie` records in Python; only drones with an event cost Python time.

Parameter vectors (built once per simulation by :class:`rl.sim.drone_sim.DroneSim`):

``par`` (float64)
    step_km, dt_min, damping, delivery_km, dock_km, start_min, horizon_min, then the reward
    weights obstacle, redundant_visit, delivery_scale, battery_loss, step_cost, proximity_km,
    proximity, collision_km, collision, approach_per_km, unreturned, and the truck airspace.
``ipar`` (int64)
    damped dynamics (0/1), battery_steps, load_steps, max_steps.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rl.sim.kernels.events import (
    AIRSPACE_KM,
    BATTERY_STEPS,
    DAMPED,
    DAMPING,
    DOCK_KM,
    DONE,
    DT_MIN,
    FLYING,
    HORIZON_MIN,
    LOAD_STEPS,
    LOADING,
    LOST,
    MAX_STEPS,
    READY,
    START_MIN,
    STEP_KM,
    W_APPROACH,
    W_BATTERY,
    W_OBSTACLE,
    W_STEP,
    W_UNRETURNED,
    deliver,
    proximity,
    seg_point,
)
from rl.sim.kernels.geometry import enters, geodesic_row, segments_from


@njit(cache=True)
def remaining(allowed: np.ndarray, served: np.ndarray) -> np.ndarray:
    """``(N,)`` whether each drone still has an unserved customer it may serve."""
    out = np.zeros(allowed.shape[0], dtype=np.bool_)
    for i in range(allowed.shape[0]):
        for k in range(allowed.shape[1]):
            if allowed[i, k] and not served[k]:
                out[i] = True
                break
    return out


@njit(cache=True)
def values(rewards: np.ndarray, t: int, par: np.ndarray) -> np.ndarray:
    """Reward each customer would pay if delivered at step ``t`` (linear decay)."""
    clock = par[START_MIN] + t * par[DT_MIN]
    return rewards * max(0.0, 1.0 - clock / par[HORIZON_MIN])


@njit(cache=True)
def potential(
    g: np.ndarray, served: np.ndarray, carrying: np.ndarray, allowed: np.ndarray
) -> np.ndarray:
    """Geodesic km to each drone's target: nearest open customer while carrying, else truck."""
    n, c = allowed.shape
    phi = np.empty(n)
    for i in range(n):
        gc, open_ = np.inf, False
        for k in range(c):
            if allowed[i, k] and not served[k]:
                open_ = True
                gc = min(gc, g[i, k])
        x = gc if carrying[i] and open_ else g[i, c]
        phi[i] = x if math.isfinite(x) else 0.0
    return phi


@njit(cache=True)
def finish_loading(
    status: np.ndarray,
    load_left: np.ndarray,
    carrying: np.ndarray,
    battery: np.ndarray,
    allowed: np.ndarray,
    served: np.ndarray,
    battery_steps: int,
) -> None:
    """Loaded drones become READY with a full battery; parked drones with nothing left, DONE."""
    rem = remaining(allowed, served)
    for i in range(status.shape[0]):
        if status[i] == LOADING and load_left[i] <= 0:
            carrying[i] = True
            battery[i] = battery_steps
            status[i] = READY
        if (status[i] == LOADING or status[i] == READY) and not rem[i]:
            status[i] = DONE


@njit(cache=True)
def refresh(
    pos: np.ndarray,
    gpos: np.ndarray,
    dirs: np.ndarray,
    step_km: float,
    targets: np.ndarray,
    gverts: np.ndarray,
    tv: np.ndarray,
    geom: tuple,  # type: ignore[type-arg]
    g: np.ndarray,
    w: np.ndarray,
    move_ok: np.ndarray,
) -> None:
    """Geodesics from the drones (``g``, ``w``) and which moves stay clear (``move_ok``).

    They depend on the position only, so a drone still where it was at its last refresh
    (``gpos``: parked, loading, lost, hovering) keeps its rows; the others are recomputed.
    """
    nv, na = gverts.shape[0], dirs.shape[0]
    vis, d_v = np.empty(nv, dtype=np.int64), np.empty(nv)
    blocked_v, blocked_t = np.empty(nv, dtype=np.bool_), np.empty(targets.shape[0], dtype=np.bool_)
    cand, blocked = np.empty((na - 1, 2)), np.empty(na - 1, dtype=np.bool_)
    for i in range(pos.shape[0]):
        px, py = pos[i, 0], pos[i, 1]
        if px == gpos[i, 0] and py == gpos[i, 1]:
            continue
        geodesic_row(px, py, targets, gverts, tv, geom, g[i], w[i], vis, d_v, blocked_v, blocked_t)
        for j in range(1, na):
            cand[j - 1, 0], cand[j - 1, 1] = px + dirs[j, 0] * step_km, py + dirs[j, 1] * step_km
        segments_from(px, py, cand, geom, blocked)
        move_ok[i, 0] = True
        for j in range(1, na):
            move_ok[i, j] = not blocked[j - 1]
        gpos[i, 0], gpos[i, 1] = px, py


@njit(cache=True)
def step(
    actions: np.ndarray,
    t: int,
    par: np.ndarray,
    ipar: np.ndarray,
    dirs: np.ndarray,
    state: tuple,  # type: ignore[type-arg]
    world: tuple,  # type: ignore[type-arg]
    geom: tuple,  # type: ignore[type-arg]
    events: tuple,  # type: ignore[type-arg]
) -> tuple:  # type: ignore[type-arg]
    """One step of every drone (``t`` is the step being completed, already incremented).

    ``state`` = (pos, vel, battery, carrying, status, load_left, served, served_by,
    served_min, in_contact, g, w, move_ok, phi, gpos), mutated in place; ``world`` = (customers,
    truck, rewards, allowed, targets, gverts, tv). ``events`` = (customer, closest, new,
    docked, lost, airborne) are overwritten: the customer each drone delivered (-1 for none)
    and where along its move, where the move ended (before docking snaps to the truck),
    whether it docked or was lost, and whether it was airborne during the move (paths).

    Returns
    -------
    tuple
        ``(rewards, terminated, truncated, launched drone or -1, its launch x, y, counts)``
        with ``counts = (blocked, redundant, delivered, collisions, battery_losses, docked)``.
    """
    pos, vel, battery, carrying, status, load_left, served, served_by = state[:8]
    served_min, in_contact, g, w, move_ok, phi, gpos = state[8:]
    customers, truck, rewards, allowed, targets, gverts, tv = world
    ev_cust, ev_closest, ev_new, ev_dock, ev_lost, ev_air = events
    n, c, na = pos.shape[0], customers.shape[0], dirs.shape[0]
    step_km, dt = par[STEP_KM], par[DT_MIN]
    time_min = t * dt
    r = np.zeros(n)
    a = np.empty(n, dtype=np.int64)
    for i in range(n):
        a[i] = min(max(actions[i], 0), na - 1)
        if status[i] == LOADING:
            load_left[i] -= 1
    # One launch pad: the lowest-index READY drone that moves goes; the others hover.
    launch = -1
    for i in range(n):
        if status[i] == READY and a[i] != 0:
            if launch < 0:
                launch = i
            else:
                a[i] = 0
    movers = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        movers[i] = status[i] == FLYING or i == launch
    # Motion (a blocked move keeps the drone where it is).
    speed = step_km / dt
    old = pos.copy()
    new = np.empty((n, 2))
    blocked = np.zeros(n, dtype=np.bool_)
    n_blocked = 0
    k_damp = par[DAMPING]
    for i in range(n):
        if ipar[DAMPED]:
            vx = (1.0 - k_damp) * vel[i, 0] + k_damp * speed * dirs[a[i], 0]
            vy = (1.0 - k_damp) * vel[i, 1] + k_damp * speed * dirs[a[i], 1]
            mx, my = vx * dt, vy * dt
            blocked[i] = movers[i] and enters(
                old[i, 0], old[i, 1], old[i, 0] + mx, old[i, 1] + my, geom
            )
            vel[i, 0], vel[i, 1] = (vx, vy) if movers[i] else (0.0, 0.0)
            if blocked[i]:
                vel[i, 0], vel[i, 1] = 0.0, 0.0
        else:
            mx, my = dirs[a[i], 0] * step_km, dirs[a[i], 1] * step_km
            blocked[i] = movers[i] and not move_ok[i, a[i]]
        if not (movers[i] and not blocked[i]):
            mx, my = 0.0, 0.0
        new[i, 0], new[i, 1] = old[i, 0] + mx, old[i, 1] + my
        if not ipar[DAMPED]:
            vel[i, 0], vel[i, 1] = mx / dt, my / dt
        if blocked[i]:
            r[i] -= par[W_OBSTACLE]
            n_blocked += 1
    if launch >= 0:
        status[launch] = FLYING
    flying = status == FLYING
    vals = values(rewards, t, par)
    served_before = served.copy()
    delivered = np.zeros(n, dtype=np.bool_)
    ev_cust[:] = -1
    n_redundant, n_delivered = 0, 0
    if c:
        n_redundant, n_delivered = deliver(
            old, new, flying, (carrying, served, served_by, served_min), customers, allowed,
            vals, served_before, time_min, par, geom, r, delivered, ev_cust, ev_closest,
        )  # fmt: skip
    # Docking: an empty drone (or one with nothing left) passing the truck lands.
    rem = remaining(allowed, served)
    tx, ty = truck[0], truck[1]
    for i in range(n):
        dock = flying[i] and not delivered[i] and (not carrying[i] or not rem[i])
        if dock:
            dock = seg_point(old[i, 0], old[i, 1], new[i, 0], new[i, 1], tx, ty)[0] <= par[DOCK_KM]
        if dock:
            dock = not enters(new[i, 0], new[i, 1], tx, ty, geom)
        ev_dock[i], ev_air[i] = dock, flying[i]
        ev_new[i, 0], ev_new[i, 1] = new[i, 0], new[i, 1]
        pos[i, 0], pos[i, 1] = new[i, 0], new[i, 1]
        if dock:
            pos[i, 0], pos[i, 1] = tx, ty
            vel[i, 0], vel[i, 1] = 0.0, 0.0
            if not carrying[i] and rem[i]:
                status[i] = LOADING
                load_left[i] = ipar[LOAD_STEPS]
            else:
                status[i] = DONE
    # Battery, then the flight cost.
    n_lost, n_docked = 0, 0
    for i in range(n):
        n_docked += ev_dock[i]
        ev_lost[i] = False
        if status[i] == FLYING:
            battery[i] -= 1
            if battery[i] <= 0:
                status[i] = LOST
                r[i] -= par[W_BATTERY]
                ev_lost[i] = True
                n_lost += 1
        if status[i] == FLYING:
            r[i] -= par[W_STEP]
    # Proximity and collisions between airborne drones away from the truck.
    air = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        air[i] = (
            status[i] == FLYING and math.hypot(pos[i, 0] - tx, pos[i, 1] - ty) > par[AIRSPACE_KM]
        )
    n_coll = proximity(pos, air, in_contact, par, r)
    # Shaping towards the target, measured against the targets before this step's events.
    refresh(pos, gpos, dirs, step_km, targets, gverts, tv, geom, g, w, move_ok)
    phi_pre = potential(g, served_before, carrying | delivered, allowed)
    for i in range(n):
        if movers[i]:
            r[i] += par[W_APPROACH] * (phi[i] - phi_pre[i])
    finish_loading(status, load_left, carrying, battery, allowed, served, ipar[BATTERY_STEPS])
    phi[:] = potential(g, served, carrying, allowed)
    terminated = True
    for i in range(n):
        terminated &= status[i] == DONE or status[i] == LOST
    truncated = (not terminated) and t >= ipar[MAX_STEPS]
    if truncated:
        for i in range(n):
            if status[i] == FLYING:
                r[i] -= par[W_UNRETURNED]
    lx, ly = (old[launch, 0], old[launch, 1]) if launch >= 0 else (0.0, 0.0)
    counts = (n_blocked, n_redundant, n_delivered, n_coll, n_lost, n_docked)
    return r, terminated, truncated, launch, lx, ly, counts
