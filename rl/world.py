"""Building the world of one episode: the truck, customers and obstacles of a stop.

A :class:`~rl.config.ScenarioConfig` is turned into a fresh random layout from the env's
``np_random``; a :class:`~rl.config.StopScenario` is used as given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.instance import DroneSpec
from rl.config import EnvOptions, Scenario, ScenarioConfig, StopScenario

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


def _inside_rect(pts: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.all((pts > lo) & (pts < hi), axis=-1)


def generate(cfg: ScenarioConfig, rng: np.random.Generator, options: EnvOptions) -> Layout:
    """A random layout for ``cfg``: normal customers, non-overlapping rectangular obstacles."""
    n_c = cfg.n_customers
    if cfg.customers_max is not None:
        n_c = int(rng.integers(cfg.n_customers, cfg.customers_max + 1))
    pts: list[np.ndarray] = []
    while len(pts) < n_c:
        p = rng.normal(0.0, cfg.customer_sigma_km, size=2)
        r = float(np.hypot(*p))
        if 0.15 <= r <= cfg.customer_max_km:
            pts.append(p)
    customers = np.array(pts)
    rewards = cfg.customer_reward * np.clip(rng.normal(1.0, 0.2, size=n_c), 0.5, 1.5)
    truck = np.zeros(2)
    rects: list[tuple[np.ndarray, np.ndarray]] = []
    obstacles: list[np.ndarray] = []
    tries = 0
    while len(obstacles) < cfg.n_obstacles and tries < 500:
        tries += 1
        rad = cfg.customer_max_km * 0.8 * np.sqrt(rng.uniform())
        ang = rng.uniform(0, 2 * np.pi)
        w, h = rng.uniform(*cfg.obstacle_km, size=2)
        c = np.array([rad * np.cos(ang), rad * np.sin(ang)])
        half = np.array([w / 2, h / 2])
        lo, hi = c - half, c + half
        if _inside_rect(truck, lo - TRUCK_CLEARANCE_KM, hi + TRUCK_CLEARANCE_KM):
            continue
        if _inside_rect(customers, lo - CUSTOMER_CLEARANCE_KM, hi + CUSTOMER_CLEARANCE_KM).any():
            continue
        g = OBSTACLE_GAP_KM
        if any(np.all((lo - g < h2) & (hi + g > l2)) for l2, h2 in rects):
            continue
        rects.append((lo, hi))
        obstacles.append(_rect(c[0], c[1], w, h))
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
