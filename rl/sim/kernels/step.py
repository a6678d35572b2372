"""The compiled drone-stop step (see :mod:`rl.sim.drone_sim` for the rules it implements).

:func:`step` advances every drone of one :class:`rl.sim.drone_sim.DroneSim` by one step in a single
call: handling, launch, motion, deliveries, docking, battery, proximity, the geodesic refresh
and the shaping reward. It mutates the simulation's state arrays in place and reports the
per-drone events (launch, delivery, docking, loss) that :class:`rl.sim.drone_sim.DroneSim` turns
into :class:`rl.sim.drone_sim.FlightRecord` records in Python; only drones with an event cost
Python time.

``par`` (float64) and ``ipar`` (int64) are the parameter vectors of
:mod:`rl.sim.kernels.params`, packed once per simulation by :func:`rl.sim.kernels.params.pack`.
Each phase of the step is its own function, called in the order of the rules; they share
the per-drone reward vector ``r`` and add to it in that order, so the sums stay
bit-identical to the single function they were split from.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rl.sim.kernels.events import collisions, deliver, dock, drain_batteries
from rl.sim.kernels.geometry import GRAZE_KM, enters, geodesic_row, segments_from
from rl.sim.kernels.params import (
    BATTERY_STEPS,
    CONTINUOUS,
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
)

#: Halvings that find where a blocked continuous move meets the obstacle (1/4096 of it).
CONTACT_BISECTIONS = 12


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
    fast: bool,
) -> None:
    """Geodesics from the drones (``g``, ``w``) and which moves stay clear (``move_ok``).

    They depend on the position only, so a drone still where it was at its last refresh
    (``gpos``: parked, loading, lost, hovering) keeps its rows; the others are recomputed,
    but a drone at exactly the point of the drone recomputed just before copies its rows
    (the same function of the same point: all drones at the truck when a stop begins).
    With continuous actions ``move_ok`` has no column (and ``dirs`` only the hover row):
    only the geodesics are computed, with ``fast`` lengths
    (:func:`rl.sim.kernels.geometry.geodesic_row`).
    """
    nv, na = gverts.shape[0], move_ok.shape[1]
    vis, d_v = np.empty(nv, dtype=np.int64), np.empty(nv)
    blocked_v, blocked_t = np.empty(nv, dtype=np.bool_), np.empty(targets.shape[0], dtype=np.bool_)
    nc = max(na - 1, 0)
    cand, blocked = np.empty((nc, 2)), np.empty(nc, dtype=np.bool_)
    last = -1  # the last drone recomputed here: one at the same point copies its rows
    for i in range(pos.shape[0]):
        px, py = pos[i, 0], pos[i, 1]
        if px == gpos[i, 0] and py == gpos[i, 1]:
            continue
        gpos[i, 0], gpos[i, 1] = px, py
        if last >= 0 and px == pos[last, 0] and py == pos[last, 1]:
            g[i] = g[last]
            w[i] = w[last]
            move_ok[i] = move_ok[last]
            continue
        last = i
        geodesic_row(
            px, py, targets, gverts, tv, geom, g[i], w[i], vis, d_v, blocked_v, blocked_t, fast
        )
        if na == 0:
            continue
        for j in range(1, na):
            cand[j - 1, 0], cand[j - 1, 1] = px + dirs[j, 0] * step_km, py + dirs[j, 1] * step_km
        segments_from(px, py, cand, geom, blocked)
        move_ok[i, 0] = True
        for j in range(1, na):
            move_ok[i, j] = not blocked[j - 1]


@njit(cache=True, inline="always")
def _launch(actions: np.ndarray, status: np.ndarray, load_left: np.ndarray, na: int) -> tuple:  # type: ignore[type-arg]
    """Clipped actions, one handling step of loading drones, and the launch pad.

    One launch pad: the lowest-index READY drone that moves goes; the others hover. Returns
    ``(actions, launching drone or -1, movers)``, the movers being the airborne drones and
    the launching one.
    """
    n = actions.shape[0]
    a = np.empty(n, dtype=np.int64)
    for i in range(n):
        a[i] = min(max(actions[i], 0), na - 1)
        if status[i] == LOADING:
            load_left[i] -= 1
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
    return a, launch, movers


@njit(cache=True, inline="always")
def _launch_continuous(cmd: np.ndarray, status: np.ndarray, load_left: np.ndarray) -> tuple:  # type: ignore[type-arg]
    """:func:`_launch` for velocity commands: ``(unit-clipped commands, launch, movers)``.

    A command whose norm exceeds 1 is scaled to unit length, a non-finite one is hover
    (zero), and a READY drone "moves" when its command is not zero.
    """
    n = cmd.shape[0]
    u = np.zeros((n, 2))
    for i in range(n):
        cx, cy = cmd[i, 0], cmd[i, 1]
        if math.isfinite(cx) and math.isfinite(cy):
            norm = math.hypot(cx, cy)
            if norm > 1.0:
                cx, cy = cx / norm, cy / norm
            u[i, 0], u[i, 1] = cx, cy
        if status[i] == LOADING:
            load_left[i] -= 1
    launch = -1
    for i in range(n):
        if status[i] == READY and (u[i, 0] != 0.0 or u[i, 1] != 0.0):
            if launch < 0:
                launch = i
            else:
                u[i, 0], u[i, 1] = 0.0, 0.0
    movers = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        movers[i] = status[i] == FLYING or i == launch
    return u, launch, movers


@njit(cache=True, inline="always")
def _move(
    a: np.ndarray,
    movers: np.ndarray,
    old: np.ndarray,
    vel: np.ndarray,
    move_ok: np.ndarray,
    dirs: np.ndarray,
    damped: bool,
    step_km: float,
    dt: float,
    k_damp: float,
    w_obstacle: float,
    geom: tuple,  # type: ignore[type-arg]
    r: np.ndarray,
) -> tuple:  # type: ignore[type-arg]
    """Where each drone's move ends (a blocked move keeps it where it is); updates ``vel``.

    Returns ``(new positions, blocked moves)``; blocked moves are charged into ``r``.
    """
    n = old.shape[0]
    speed = step_km / dt
    new = np.empty((n, 2))
    n_blocked = 0
    for i in range(n):
        if damped:
            vx = (1.0 - k_damp) * vel[i, 0] + k_damp * speed * dirs[a[i], 0]
            vy = (1.0 - k_damp) * vel[i, 1] + k_damp * speed * dirs[a[i], 1]
            mx, my = vx * dt, vy * dt
            blocked = movers[i] and enters(
                old[i, 0], old[i, 1], old[i, 0] + mx, old[i, 1] + my, geom
            )
            vel[i, 0], vel[i, 1] = (vx, vy) if movers[i] else (0.0, 0.0)
            if blocked:
                vel[i, 0], vel[i, 1] = 0.0, 0.0
        else:
            mx, my = dirs[a[i], 0] * step_km, dirs[a[i], 1] * step_km
            blocked = movers[i] and not move_ok[i, a[i]]
        if not (movers[i] and not blocked):
            mx, my = 0.0, 0.0
        new[i, 0], new[i, 1] = old[i, 0] + mx, old[i, 1] + my
        if not damped:
            vel[i, 0], vel[i, 1] = mx / dt, my / dt
        if blocked:
            r[i] -= w_obstacle
            n_blocked += 1
    return new, n_blocked


@njit(cache=True)
def _free_move(ox: float, oy: float, ex: float, ey: float, geom: tuple) -> bool:  # type: ignore[type-arg]
    """Whether a continuous move ``o -> e`` may be flown: it grazes no obstacle by more than
    :data:`~rl.sim.kernels.geometry.GRAZE_KM`, and it ends strictly outside every obstacle
    (to the geodesics' own tolerance, so that the next step's shortest paths exist)."""
    if not enters(ox, oy, ex, ey, geom):  # the common case: one test
        return True
    return not enters(ox, oy, ex, ey, geom, GRAZE_KM) and not enters(ex, ey, ex, ey, geom)


@njit(cache=True)
def _slide(ox: float, oy: float, mx: float, my: float, lo: float, geom: tuple) -> tuple:  # type: ignore[type-arg]
    """The move flown instead of a blocked ``m`` from ``o``: the free part ``lo * m`` before
    the contact, or, when longer along ``m``, ``m`` less its component along the normal of
    one of the obstacle faces near the move (sliding along that face), if that is free.

    Sliding is what keeps a drone that hugs a wall and is commanded a hair into it moving:
    without it every fraction of the move ends inside, and the drone stays put."""
    verts, normals, valid, _, _, box = geom[:6]
    bx, by = lo * mx, lo * my
    best = bx * mx + by * my
    lox, hix = min(ox, ox + mx), max(ox, ox + mx)
    loy, hiy = min(oy, oy + my), max(oy, oy + my)
    for p in range(box.shape[0]):
        if not (lox <= box[p, 2] and hix >= box[p, 0] and loy <= box[p, 3] and hiy >= box[p, 1]):
            continue
        for v in range(verts.shape[1]):
            if not valid[p, v]:
                continue
            nx, ny = normals[p, v, 0], normals[p, v, 1]
            dot = mx * nx + my * ny
            sx, sy = mx - dot * nx, my - dot * ny
            gain = sx * mx + sy * my
            if gain > best and _free_move(ox, oy, ox + sx, oy + sy, geom):
                bx, by, best = sx, sy, gain
    return bx, by


@njit(cache=True, inline="always")
def _move_continuous(
    u: np.ndarray,
    movers: np.ndarray,
    old: np.ndarray,
    vel: np.ndarray,
    damped: bool,
    step_km: float,
    dt: float,
    k_damp: float,
    w_obstacle: float,
    geom: tuple,  # type: ignore[type-arg]
    r: np.ndarray,
) -> tuple:  # type: ignore[type-arg]
    """:func:`_move` for the unit-clipped velocity commands ``u``.

    Kinematic: the move is ``u * step_km``. Damped: ``v <- (1 - k) v + k * speed * u``,
    clipped to the speed, and the move is ``v * dt``. A move whose segment enters an
    obstacle interior (by more than :data:`~rl.sim.kernels.geometry.GRAZE_KM`) is blocked:
    the drone flies only the part before the contact (to within ``2**-CONTACT_BISECTIONS``
    of the move) or slides along a wall (:func:`_slide`), and pays the obstacle penalty.
    Moving on rather than staying where it was means the next step starts from a new point,
    so a deterministic policy cannot repeat the same blocked move for ever. Returns
    ``(new positions, blocked moves)``.
    """
    n = old.shape[0]
    speed = step_km / dt
    new = np.empty((n, 2))
    n_blocked = 0
    for i in range(n):
        if damped:
            vx = (1.0 - k_damp) * vel[i, 0] + k_damp * speed * u[i, 0]
            vy = (1.0 - k_damp) * vel[i, 1] + k_damp * speed * u[i, 1]
            norm = math.hypot(vx, vy)
            if norm > speed:
                vx, vy = vx / norm * speed, vy / norm * speed
            mx, my = vx * dt, vy * dt
        else:
            mx, my = u[i, 0] * step_km, u[i, 1] * step_km
            vx, vy = mx / dt, my / dt
        if not movers[i]:
            mx, my, vx, vy = 0.0, 0.0, 0.0, 0.0
        ox, oy = old[i, 0], old[i, 1]
        if (mx != 0.0 or my != 0.0) and not _free_move(ox, oy, ox + mx, oy + my, geom):
            # stop short of the obstacle: the longest free part of the move, by bisection
            lo, hi = 0.0, 1.0
            for _ in range(CONTACT_BISECTIONS):
                mid = 0.5 * (lo + hi)
                if _free_move(ox, oy, ox + mid * mx, oy + mid * my, geom):
                    lo = mid
                else:
                    hi = mid
            mx, my = _slide(ox, oy, mx, my, lo, geom)
            vx, vy = mx / dt, my / dt
            r[i] -= w_obstacle
            n_blocked += 1
        new[i, 0], new[i, 1] = old[i, 0] + mx, old[i, 1] + my
        vel[i, 0], vel[i, 1] = vx, vy
    return new, n_blocked


@njit(cache=True, inline="always")
def _episode_end(status: np.ndarray, truncate: bool, w_unreturned: float, r: np.ndarray) -> tuple:  # type: ignore[type-arg]
    """``(terminated, truncated)``; at truncation drones still away pay ``w_unreturned``."""
    terminated = True
    for i in range(status.shape[0]):
        terminated &= status[i] == DONE or status[i] == LOST
    truncated = (not terminated) and truncate
    if truncated:
        for i in range(status.shape[0]):
            if status[i] == FLYING:
                r[i] -= w_unreturned
    return terminated, truncated


@njit(cache=True)
def step(
    actions: np.ndarray,
    cmd: np.ndarray,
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

    ``actions`` (int, ``(N,)``) are read for a discrete action set, ``cmd`` (float,
    ``(N, 2)``) for continuous velocity commands (``ipar[CONTINUOUS]``); the other is ignored.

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
    ev_cust, ev_closest, _, ev_dock, ev_lost, _ = events
    n = pos.shape[0]
    r = np.zeros(n)
    old = pos.copy()
    if ipar[CONTINUOUS] != 0:
        u, launch, movers = _launch_continuous(cmd, status, load_left)
        new, n_blocked = _move_continuous(
            u, movers, old, vel, ipar[DAMPED] != 0, par[STEP_KM], par[DT_MIN], par[DAMPING],
            par[W_OBSTACLE], geom, r,
        )  # fmt: skip
    else:
        a, launch, movers = _launch(actions, status, load_left, dirs.shape[0])
        new, n_blocked = _move(
            a, movers, old, vel, move_ok, dirs, ipar[DAMPED] != 0, par[STEP_KM], par[DT_MIN],
            par[DAMPING], par[W_OBSTACLE], geom, r,
        )  # fmt: skip
    if launch >= 0:
        status[launch] = FLYING
    flying = status == FLYING
    served_before = served.copy()
    delivered = np.zeros(n, dtype=np.bool_)
    ev_cust[:] = -1
    n_redundant, n_delivered = deliver(
        old, new, flying, (carrying, served, served_by, served_min), customers, allowed,
        values(rewards, t, par), served_before, t * par[DT_MIN], par, geom, r, delivered,
        ev_cust, ev_closest,
    )  # fmt: skip
    dock(old, new, flying, delivered, remaining(allowed, served),
         (pos, vel, carrying, status, load_left), truck[0], truck[1], par[DOCK_KM],
         ipar[LOAD_STEPS], geom, (events[2], ev_dock, events[5]))  # fmt: skip
    n_docked = int(ev_dock.sum())
    n_lost = drain_batteries(status, battery, ev_lost, par[W_BATTERY], par[W_STEP], r)
    n_coll = collisions(pos, status, truck[0], truck[1], in_contact, par, r)
    # Shaping towards the target, measured against the targets before this step's events.
    refresh(pos, gpos, dirs, par[STEP_KM], targets, gverts, tv, geom, g, w, move_ok,
            ipar[CONTINUOUS] != 0)  # fmt: skip
    phi_pre = potential(g, served_before, carrying | delivered, allowed)
    for i in range(n):
        if movers[i]:
            r[i] += par[W_APPROACH] * (phi[i] - phi_pre[i])
    finish_loading(status, load_left, carrying, battery, allowed, served, ipar[BATTERY_STEPS])
    phi[:] = potential(g, served, carrying, allowed)
    terminated, truncated = _episode_end(status, t >= ipar[MAX_STEPS], par[W_UNRETURNED], r)
    lx, ly = (old[launch, 0], old[launch, 1]) if launch >= 0 else (0.0, 0.0)
    counts = (n_blocked, n_redundant, n_delivered, n_coll, n_lost, n_docked)
    return r, terminated, truncated, launch, lx, ly, counts
