"""Parts of the compiled drone-stop step: deliveries, docking, batteries and proximity.

Split out of :mod:`rl.sim.kernels.step` (which calls them once per step) only to keep modules
small; the arithmetic is unchanged, so trajectories are bit-identical. ``par`` is the float
parameter vector of :mod:`rl.sim.kernels.params`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rl.sim.kernels.geometry import enters
from rl.sim.kernels.params import (
    AIRSPACE_KM,
    COLL_KM,
    DELIVERY_KM,
    DONE,
    FLYING,
    LOADING,
    LOST,
    PROX_KM,
    W_COLL,
    W_DELIVERY,
    W_PROX,
    W_REDUNDANT,
)


@njit(cache=True)
def seg_point(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> tuple:  # type: ignore[type-arg]
    """Distance from ``p`` to the segment ``a -> b`` and the parameter of the closest point."""
    abx, aby = bx - ax, by - ay
    den = abx * abx + aby * aby
    t = 0.0
    if den > 0:
        t = min(max(((px - ax) * abx + (py - ay) * aby) / den, 0.0), 1.0)
    return math.hypot(ax + t * abx - px, ay + t * aby - py), t


@njit(cache=True, inline="always")
def _reached(
    old: np.ndarray,
    new: np.ndarray,
    flying: np.ndarray,
    carrying: np.ndarray,
    customers: np.ndarray,
    allowed: np.ndarray,
    served_before: np.ndarray,
    par: np.ndarray,
    r: np.ndarray,
    tpar: np.ndarray,
    keys: np.ndarray,
    cand: np.ndarray,
) -> tuple:  # type: ignore[type-arg]
    """Which customers each move passes within the delivery radius of.

    Charges the redundant visits (already served customers reached from outside the radius)
    into ``r``; fills ``tpar[i, k]`` (where along the move the closest point lies) and the
    delivery candidates ``cand`` (``i * c + k``) with their arrival ``keys``. Returns
    ``(candidates, redundant visits)``.
    """
    n, c = old.shape[0], customers.shape[0]
    dkm = par[DELIVERY_KM]
    n_cand, n_redundant = 0, 0
    # Only customers in the move's box grown by the radius can be reached (the margin
    # keeps every borderline case for the exact test).
    reach = dkm * (1.0 + 1e-9) + 1e-12
    for i in range(n):
        red = 0
        lox, hix = min(old[i, 0], new[i, 0]) - reach, max(old[i, 0], new[i, 0]) + reach
        loy, hiy = min(old[i, 1], new[i, 1]) - reach, max(old[i, 1], new[i, 1]) + reach
        for k in range(c if flying[i] else 0):
            cx, cy = customers[k, 0], customers[k, 1]
            if cx < lox or cx > hix or cy < loy or cy > hiy:
                continue
            d, tpar[i, k] = seg_point(old[i, 0], old[i, 1], new[i, 0], new[i, 1], cx, cy)
            if not d <= dkm:
                continue
            if served_before[k] and flying[i] and math.hypot(old[i, 0] - cx, old[i, 1] - cy) > dkm:
                red += 1
            if flying[i] and carrying[i] and allowed[i, k] and not served_before[k]:
                keys[n_cand], cand[n_cand] = tpar[i, k] + d, i * c + k
                n_cand += 1
        r[i] -= par[W_REDUNDANT] * red
        n_redundant += red
    return n_cand, n_redundant


@njit(cache=True, inline="always")
def _sort_by_arrival(keys: np.ndarray, cand: np.ndarray, n_cand: int) -> None:
    """Stable insertion sort of the first ``n_cand`` candidates by arrival key.

    Stable so that ties go by (drone, customer) order; the lists are short.
    """
    for x in range(1, n_cand):
        kx, cx_ = keys[x], cand[x]
        y = x - 1
        while y >= 0 and keys[y] > kx:
            keys[y + 1], cand[y + 1] = keys[y], cand[y]
            y -= 1
        keys[y + 1], cand[y + 1] = kx, cx_


@njit(cache=True)
def deliver(
    old: np.ndarray,
    new: np.ndarray,
    flying: np.ndarray,
    state: tuple,  # type: ignore[type-arg]
    customers: np.ndarray,
    allowed: np.ndarray,
    vals: np.ndarray,
    served_before: np.ndarray,
    time_min: float,
    par: np.ndarray,
    geom: tuple,  # type: ignore[type-arg]
    r: np.ndarray,
    delivered: np.ndarray,
    ev_cust: np.ndarray,
    ev_closest: np.ndarray,
) -> tuple:  # type: ignore[type-arg]
    """Deliveries of this step's moves ``old -> new``: first arrival only, redundant visits.

    ``state`` = (carrying, served, served_by, served_min), mutated in place, as are ``new``
    (a delivering drone stops on its customer), ``r``, ``delivered`` and the events.
    Returns ``(redundant visits, deliveries)``.
    """
    carrying, served, served_by, served_min = state
    n, c = old.shape[0], customers.shape[0]
    if not c:
        return 0, 0
    tpar = np.empty((n, c))
    keys = np.empty(n * c)
    cand = np.empty(n * c, dtype=np.int64)
    n_cand, n_redundant = _reached(
        old, new, flying, carrying, customers, allowed, served_before, par, r, tpar, keys, cand
    )
    # First arrival wins: earliest along the move, ties by (drone, customer) order.
    _sort_by_arrival(keys, cand, n_cand)
    n_delivered = 0
    for x in range(n_cand):
        i, k = cand[x] // c, cand[x] % c
        if delivered[i] or served[k]:
            continue
        px = old[i, 0] + tpar[i, k] * (new[i, 0] - old[i, 0])
        py = old[i, 1] + tpar[i, k] * (new[i, 1] - old[i, 1])
        if enters(px, py, customers[k, 0], customers[k, 1], geom):
            continue
        delivered[i], served[k], served_by[k], served_min[k] = True, True, i, time_min
        new[i, 0], new[i, 1] = customers[k, 0], customers[k, 1]
        r[i] += par[W_DELIVERY] * vals[k]
        carrying[i] = False
        n_delivered += 1
        ev_cust[i], ev_closest[i, 0], ev_closest[i, 1] = k, px, py
    return n_redundant, n_delivered


@njit(cache=True, inline="always")
def dock(
    old: np.ndarray,
    new: np.ndarray,
    flying: np.ndarray,
    delivered: np.ndarray,
    rem: np.ndarray,
    state: tuple,  # type: ignore[type-arg]
    tx: float,
    ty: float,
    dock_km: float,
    load_steps: int,
    geom: tuple,  # type: ignore[type-arg]
    events: tuple,  # type: ignore[type-arg]
) -> None:
    """Docking: an empty drone (or one with nothing left) passing the truck at ``tx, ty`` lands.

    Moves every drone to ``new`` (docked ones onto the truck) and records the move's end,
    whether it docked and whether it was airborne. ``state`` = (pos, vel, carrying, status,
    load_left), ``events`` = (move ends, docked, airborne), all mutated in place.
    """
    pos, vel, carrying, status, load_left = state
    ev_new, ev_dock, ev_air = events
    for i in range(pos.shape[0]):
        dock = flying[i] and not delivered[i] and (not carrying[i] or not rem[i])
        if dock:
            dock = seg_point(old[i, 0], old[i, 1], new[i, 0], new[i, 1], tx, ty)[0] <= dock_km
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
                load_left[i] = load_steps
            else:
                status[i] = DONE


@njit(cache=True, inline="always")
def drain_batteries(
    status: np.ndarray,
    battery: np.ndarray,
    ev_lost: np.ndarray,
    w_battery: float,
    w_step: float,
    r: np.ndarray,
) -> int:
    """One step of battery for every airborne drone, then the flight cost; drones lost."""
    n_lost = 0
    for i in range(status.shape[0]):
        ev_lost[i] = False
        if status[i] == FLYING:
            battery[i] -= 1
            if battery[i] <= 0:
                status[i] = LOST
                r[i] -= w_battery
                ev_lost[i] = True
                n_lost += 1
        if status[i] == FLYING:
            r[i] -= w_step
    return n_lost


@njit(cache=True, inline="always")
def collisions(
    pos: np.ndarray,
    status: np.ndarray,
    tx: float,
    ty: float,
    in_contact: np.ndarray,
    par: np.ndarray,
    r: np.ndarray,
) -> int:
    """Proximity and collisions between airborne drones away from the truck; new collisions."""
    n = pos.shape[0]
    air = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        away = math.hypot(pos[i, 0] - tx, pos[i, 1] - ty) > par[AIRSPACE_KM]
        air[i] = status[i] == FLYING and away
    return proximity(pos, air, in_contact, par, r)


@njit(cache=True)
def proximity(
    pos: np.ndarray,
    air: np.ndarray,
    in_contact: np.ndarray,
    par: np.ndarray,
    r: np.ndarray,
) -> int:
    """Proximity and new-collision penalties between airborne drones; new collisions.

    ``in_contact`` (pairs touching after this step) is updated in place.
    """
    n = pos.shape[0]
    n_coll = 0
    if air.sum() > 1:
        near = max(par[PROX_KM], par[COLL_KM])  # farther apart on one axis: neither applies
        for i in range(n):
            close, new_contact = False, 0
            for j in range(n):
                contact = False
                dx, dy = pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1]
                if air[i] and air[j] and i != j and abs(dx) < near and abs(dy) < near:
                    dd = math.hypot(dx, dy)
                    close |= dd < par[PROX_KM]
                    contact = dd < par[COLL_KM]
                    if contact and not in_contact[i, j]:
                        new_contact += 1
                        if j > i:
                            n_coll += 1
                in_contact[i, j] = contact
            if close:
                r[i] -= par[W_PROX]
            r[i] -= par[W_COLL] * new_contact
    else:
        in_contact[:] = False
    return n_coll
