"""The teacher the actor imitates (:mod:`rl.training.imitation`): a hand-written controller
whose every decision can be read off the drone's own observation.

* **Which customer** (:func:`teacher_targets`): while carrying a parcel, the open customer it
  may serve that no rival is closer to (a rival: another parcel-carrying drone that may
  serve that customer too) with the smallest ``(out + back + handling) / reward`` -- Smith's
  rule, which orders one drone's sorties for the largest sum of linearly fading rewards;
  otherwise the truck.
* **How to fly there** (:func:`teacher_commands`): full speed along the waypoint direction
  of the shortest path, turned by the smallest of :data:`TURNS_DEG` that keeps the step
  clear of the other airborne drones' next steps (their current velocities): a turn costs
  ``1 - cos(angle)``, coming within ``collision_km`` 5, within ``proximity_km`` up to 0.3.

The observation carries each open customer's waypoint direction, geodesic distance,
battery margin of the round trip (hence ``out + back``), current value and share of closer
rivals, and the nearest airborne drones' offsets and velocities, so a policy can copy both
decisions. Measured on 100 episodes each (``EnvOptions(assignment="lpt",
clearance_km=0.001)``, 2026-12-15): average reward 61.14 / 131.14 / 522.28 on
paper-s/m/l against the scripted controller's 61.06 / 131.01 / 520.61, collisions 0.00 /
0.01 / 0.08 per episode against 0.00 / 0.07 / 0.88, flight / shortest 0.988 / 0.994 /
0.997.
"""

from __future__ import annotations

import numpy as np

from rl.agents.numpy_actor import POINTER_TURNS_DEG
from rl.sim.drone_sim import FLYING, READY, DroneSim

#: The turns (degrees) the teacher may take off the waypoint direction to keep clear: the
#: ones a ``"pointer-turn"`` actor scores, so that its clone learns which one it took.
TURNS_DEG = POINTER_TURNS_DEG
#: Look only at drones within this many steps (a closer approach needs them nearer).
_LOOK_STEPS = 3.0


def teacher_targets(sim: DroneSim) -> np.ndarray:
    """The target column of ``sim.G`` per drone (see the module docstring): a customer
    index, ``c`` for the truck, -1 for a drone that cannot move."""
    c = sim.c
    target = np.full(sim.n, -1, dtype=np.int64)
    movable = (sim.status == READY) | (sim.status == FLYING)
    allowed = sim.layout.allowed
    open_ = allowed & ~sim.served[None, :]
    rivals = np.nonzero(movable & sim.carrying)[0]
    back = sim.geo.from_last[:c]
    handling_km = sim.layout.drone.handling_min * sim.layout.drone.speed_kmh / 60.0
    for i in np.nonzero(movable)[0]:
        target[i] = c
        if not (sim.carrying[i] and open_[i].any()):
            continue
        dist = np.where(open_[i], sim.G[i, :c], np.inf)
        others = rivals[rivals != i]
        # a customer a rival is closer to is left to that rival
        taken = ((sim.G[others, :c] < dist[None, :]) & allowed[others]).any(axis=0)
        cost = (dist + back + handling_km) / np.maximum(sim.layout.rewards, 1e-9)
        free = np.where(taken, np.inf, cost)
        target[i] = int(np.argmin(free if np.isfinite(free).any() else cost))
    return target


def teacher_commands(sim: DroneSim, target: np.ndarray | None = None) -> np.ndarray:
    """The teacher's ``(n, 2)`` unit commands towards ``target`` (default
    :func:`teacher_targets`), turned to keep clear; zero for drones that cannot move."""
    return teacher_turns(sim, target)[0]


def teacher_turns(sim: DroneSim, target: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`teacher_commands` and the index into :data:`TURNS_DEG` of each drone's turn
    (0, straight, where no drone is near; -1 for drones that cannot move)."""
    if target is None:
        target = teacher_targets(sim)
    cmd = np.zeros((sim.n, 2))
    turn = np.where(target >= 0, 0, -1)
    moving = np.nonzero(target >= 0)[0]
    cmd[moving] = sim.W[moving, target[moving]]
    flying = np.nonzero(sim.status == FLYING)[0]
    for i in moving:
        others = flying[flying != i]
        near = others[np.hypot(*(sim.pos[others] - sim.pos[i]).T) < _LOOK_STEPS * sim.step_km]
        if len(near):
            cmd[i], turn[i] = _clear_turn(sim, int(i), near, cmd[i])
    return cmd, turn


def _clear_turn(
    sim: DroneSim, i: int, near: np.ndarray, heading: np.ndarray
) -> tuple[np.ndarray, int]:
    """``heading`` turned by the cheapest of :data:`TURNS_DEG` (see the module docstring),
    and that turn's index."""
    rw = sim.opt.reward
    their = sim.vel[near] * sim.opt.dt_min  # the others' next steps, as they fly now
    best, best_cost, best_k = heading, np.inf, 0
    for k, deg in enumerate(TURNS_DEG):
        a = np.deg2rad(deg)
        cos, sin = np.cos(a), np.sin(a)
        step = sim.step_km * np.array(
            [cos * heading[0] - sin * heading[1], sin * heading[0] + cos * heading[1]]
        )
        gap = float(_closest_approach(sim.pos[i], step, sim.pos[near], their).min())
        cost = 1.0 - cos
        if gap < 1.25 * rw.collision_km:
            cost += 5.0
        if gap < rw.proximity_km:
            cost += 0.3 * (rw.proximity_km - gap) / rw.proximity_km
        if cost < best_cost:
            best, best_cost, best_k = step / sim.step_km, cost, k
    return best, best_k


def _closest_approach(p: np.ndarray, u: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Smallest distance between ``p + t u`` and each ``q[j] + t v[j]`` over ``t in [0, 1]``."""
    d0, dv = p[None, :] - q, u[None, :] - v
    t = np.clip(-(d0 * dv).sum(axis=1) / np.maximum((dv * dv).sum(axis=1), 1e-12), 0.0, 1.0)
    gap = d0 + t[:, None] * dv
    return np.hypot(gap[:, 0], gap[:, 1])


def option_labels(sim: DroneSim, target: np.ndarray) -> np.ndarray:
    """The pointer head's option (:func:`rl.agents.heads.pointer_mean`) that flies to each
    drone's ``target``: 1 for the truck, ``2 + s`` for the customer in observation slot
    ``s``; -1 where the drone cannot move or the customer is not among its ``K`` slots.

    The slots are the drone's ``K`` nearest open customers it may serve by geodesic distance,
    ties by index, as the observation kernel orders them.
    """
    c, k = sim.c, sim.opt.k_customers
    labels = np.full(sim.n, -1, dtype=np.int64)
    open_ = sim.layout.allowed & ~sim.served[None, :]
    for i in np.nonzero(target >= 0)[0]:
        if target[i] == c:
            labels[i] = 1
            continue
        dist = np.where(open_[i], sim.G[i, :c], np.inf)
        slots = np.argsort(dist, kind="stable")[:k]
        hit = np.nonzero(slots == target[i])[0]
        labels[i] = 2 + int(hit[0]) if len(hit) and np.isfinite(dist[target[i]]) else -1
    return labels
