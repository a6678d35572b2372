"""Building the world of one episode: the truck, customers and obstacles of a stop.

A :class:`~rl.sim.config.ScenarioConfig` is turned into a fresh random layout from the env's
``np_random``; a :class:`~rl.sim.config.StopScenario` is used as given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.model.instance import DroneSpec
from rl.sim.config import EnvOptions, Scenario, ScenarioConfig, StopScenario

#: Obstacles keep this clearance (km) from the truck so that drones can always launch.
TRUCK_CLEARANCE_KM = 0.15
#: ... and this clearance from customers and from each other.
CUSTOMER_CLEARANCE_KM = 0.03
OBSTACLE_GAP_KM = 0.05


@dataclass(frozen=True)
class Layout:
    """One episode's fixed geometry and parameters (arrays in km)."""

    truck: np.ndarray  # (2,)
    customers: np.ndarray  # (C, 2)
    rewards: np.ndarray  # (C,)
    obstacles: tuple[np.ndarray, ...]
    allowed: np.ndarray  # (N, C) which drone may serve which customer
    drone: DroneSpec
    horizon_min: float
    start_min: float
    max_steps: int
    n_drones: int


def _rect(cx: float, cy: float, w: float, h: float) -> np.ndarray:
    return np.array(
        [[cx - w / 2, cy - h / 2], [cx + w / 2, cy - h / 2], [cx + w / 2, cy + h / 2],
         [cx - w / 2, cy + h / 2]]
    )  # fmt: skip


def generate(cfg: ScenarioConfig, rng: np.random.Generator, options: EnvOptions) -> Layout:
    """A random layout for ``cfg``: normal customers, non-overlapping rectangular obstacles."""
    n_c = cfg.n_customers
    if cfg.customers_max is not None:
        n_c = int(rng.integers(cfg.n_customers, cfg.customers_max + 1))
    pts: list[np.ndarray] = []
    while len(pts) < n_c:
        # One draw of as many pairs as customers are missing: a loop drawing one pair per
        # candidate would draw at least that many more, in this order, so the stream and
        # the customers are the same.
        cand = rng.normal(0.0, cfg.customer_sigma_km, size=(n_c - len(pts), 2))
        r = np.hypot(cand[:, 0], cand[:, 1])
        pts.extend(cand[(r >= 0.15) & (r <= cfg.customer_max_km)])
    customers = np.array(pts)
    points = customers.tolist()
    rewards = cfg.customer_reward * np.clip(rng.normal(1.0, 0.2, size=n_c), 0.5, 1.5)
    truck = np.zeros(2)
    # Plain floats for the rectangle tests (a reset draws dozens of candidates; numpy's
    # per-call overhead dominated); the same arithmetic, so the same layouts.
    rects: list[tuple[float, float, float, float]] = []
    obstacles: list[np.ndarray] = []
    tc, cc, g = TRUCK_CLEARANCE_KM, CUSTOMER_CLEARANCE_KM, OBSTACLE_GAP_KM
    lo_km, hi_km = (float(x) for x in cfg.obstacle_km)
    span_km = hi_km - lo_km
    tries = 0
    while len(obstacles) < cfg.n_obstacles and tries < 500:
        tries += 1
        # One draw of the four uniforms that uniform(), uniform(0, 2 pi) and
        # uniform(lo, hi, size=2) take, scaled as they scale them (low + range * u).
        u_rad, u_ang, u_w, u_h = rng.random(4).tolist()
        rad = cfg.customer_max_km * 0.8 * np.sqrt(u_rad)
        ang = 0.0 + (2 * np.pi - 0.0) * u_ang
        w, h = lo_km + span_km * u_w, lo_km + span_km * u_h
        cx, cy = float(rad * np.cos(ang)), float(rad * np.sin(ang))
        x0, y0, x1, y1 = cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2
        if x0 - tc < 0.0 < x1 + tc and y0 - tc < 0.0 < y1 + tc:  # the truck is at (0, 0)
            continue
        lx, ly, hx, hy = x0 - cc, y0 - cc, x1 + cc, y1 + cc
        if any(lx < x < hx and ly < y < hy for x, y in points):
            continue
        if any(x0 - g < px1 and y0 - g < py1 and x1 + g > px0 and y1 + g > py0
               for px0, py0, px1, py1 in rects):  # fmt: skip
            continue
        rects.append((x0, y0, x1, y1))
        obstacles.append(_rect(cx, cy, w, h))
    horizon = cfg.horizon_min or 2.0 * cfg.max_steps * options.dt_min
    return Layout(
        truck=truck,
        customers=customers,
        rewards=rewards,
        obstacles=tuple(obstacles),
        allowed=np.ones((cfg.n_drones, n_c), dtype=bool),
        drone=cfg.drone,
        horizon_min=horizon,
        start_min=0.0,
        max_steps=cfg.max_steps,
        n_drones=cfg.n_drones,
    )


def from_stop(stop: StopScenario) -> Layout:
    """The layout of an explicit stop."""
    n_c = len(stop.customers)
    allowed = np.ones((stop.n_drones, n_c), dtype=bool)
    if stop.assignment is not None:
        allowed[:] = False
        allowed[list(stop.assignment), np.arange(n_c)] = True
    return Layout(
        truck=np.asarray(stop.truck, dtype=float),
        customers=np.asarray(stop.customers, dtype=float).reshape(-1, 2),
        rewards=np.asarray(stop.rewards, dtype=float),
        obstacles=tuple(np.asarray(p, dtype=float) for p in stop.obstacles),
        allowed=allowed,
        drone=stop.drone,
        horizon_min=stop.horizon_min,
        start_min=stop.start_min,
        max_steps=stop.max_steps,
        n_drones=stop.n_drones,
    )


def make_layout(scenario: Scenario, rng: np.random.Generator, options: EnvOptions) -> Layout:
    """The layout of one episode of ``scenario``."""
    if isinstance(scenario, StopScenario):
        return from_stop(scenario)
    return generate(scenario, rng, options)
