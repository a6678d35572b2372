"""Parts of the compiled drone-stop step: deliveries and drone-drone proximity.

Split out of :mod:`rl.sim.kernels.step` (which calls them once per step) only to keep modules
small; the arithmetic is unchanged, so trajectories are bit-identical. The state codes and
the layout of the ``par`` / ``ipar`` parameter vectors live here too, as both modules use
them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rl.sim.kernels.geometry import enters

LOADING, READY, FLYING, DONE, LOST = 0, 1, 2, 3, 4
(STEP_KM, DT_MIN, DAMPING, DELIVERY_KM, DOCK_KM, START_MIN, HORIZON_MIN, W_OBSTACLE,
 W_REDUNDANT, W_DELIVERY, W_BATTERY, W_STEP, PROX_KM, W_PROX, COLL_KM, W_COLL, W_APPROACH,
 W_UNRETURNED, AIRSPACE_KM) = range(19)  # fmt: skip
DAMPED, BATTERY_STEPS, LOAD_STEPS, MAX_STEPS = range(4)


@njit(cache=True)
def seg_point(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> tuple:  # type: ignore[type-arg]
    """Distance from ``p`` to the segment ``a -> b`` and the parameter of the closest point."""
    abx, aby = bx - ax, by - ay
    den = abx * abx + aby * aby
    t = 0.0
    if den > 0:
        t = min(max(((px - ax) * abx + (py - ay) * aby) / den, 0.0), 1.0)
    return math.hypot(ax + t * abx - px, ay + t * aby - py), t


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
    n_redundant, n_delivered = 0, 0
    if c:
        dkm = par[DELIVERY_KM]
        tpar = np.empty((n, c))
        keys = np.empty(n * c)
        cand = np.empty(n * c, dtype=np.int64)
        n_cand = 0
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
                if (
                    served_before[k]
                    and flying[i]
                    and math.hypot(old[i, 0] - cx, old[i, 1] - cy) > dkm
                ):
                    red += 1
                if flying[i] and carrying[i] and allowed[i, k] and not served_before[k]:
                    keys[n_cand], cand[n_cand] = tpar[i, k] + d, i * c + k
                    n_cand += 1
            r[i] -= par[W_REDUNDANT] * red
            n_redundant += red
        # First arrival wins: earliest along the move, ties by (drone, customer) order.
        for x in range(1, n_cand):
            kx, cx_ = keys[x], cand[x]
            y = x - 1
            while y >= 0 and keys[y] > kx:
                keys[y + 1], cand[y + 1] = keys[y], cand[y]
                y -= 1
            keys[y + 1], cand[y + 1] = kx, cx_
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
