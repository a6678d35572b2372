"""Random instances in the paper's setting (sections 2, 3.3.1 and 4 of the source paper).

The setting: an 8 x 8 square-mile area (12.875 km side), trucks that start and end at one
depot (the area centre unless ``depot`` is given), parking points spread out by dart
throwing with a minimum separation, customers normally distributed around their parking
point (standard deviation ``sigma_km`` per axis), rewards ``reward_base x N(1, reward_cv)``
clipped at 0, and axis-aligned rectangular buildings as no-fly obstacles. A fraction
``near_obstacle_fraction`` of the buildings is placed across the straight line from a
parking point to one of its customers, so that sortie needs a detour. No building contains
a parking point, the depot or a customer, and every customer is within drone range of its
parking point by the true obstacle-avoiding distance (customers that are not are redrawn).

Generation is deterministic: the same config and seed give the same instance. All
coordinates are rounded to 1 m (3 decimals, km) before any check, so what is checked is
what is written.
"""

from __future__ import annotations

import math

import numpy as np

from planner.instances.presets import GeneratorConfig, check_config, preset_config
from planner.model.errors import InputError
from planner.model.geometry import FlightGeometry
from planner.model.instance import (
    Customer,
    DroneSpec,
    Instance,
    Obstacle,
    ParkingPoint,
    Point,
    Truck,
)
from planner.model.validation import check_reachable

__all__ = ["GeneratorConfig", "generate", "preset_config"]

_DECIMALS = 3
#: Buildings keep this far (km) from parking points and the depot.
_PARKING_CLEARANCE_KM = 0.05
#: Customers keep this far (km) from building walls; buildings keep twice this apart.
_WALL_CLEARANCE_KM = 0.005
_MAX_ROUNDS = 200


def generate(config: GeneratorConfig, seed: int) -> Instance:
    """Draw a validated instance from ``config`` with a numpy Generator seeded by ``seed``.

    Parameters
    ----------
    config
        The knobs; see :class:`GeneratorConfig`.
    seed
        A non-negative integer; the same config and seed give the same instance.

    Returns
    -------
    Instance
        Named ``f"{config.name}-s{seed}"``, validated once.

    Raises
    ------
    InputError
        For a bad knob, or when the buildings or customers cannot be placed.
    """
    _check_seed(seed)
    check_config(config)
    rng = np.random.default_rng(seed)
    side = config.area_km
    depot = config.depot if config.depot is not None else (side / 2.0, side / 2.0)
    depot = (round(float(depot[0]), _DECIMALS), round(float(depot[1]), _DECIMALS))

    pp = _place_parking(rng, config)
    lo, hi = config.customers_per_stop
    counts = rng.integers(lo, hi + 1, size=len(pp))
    owner = np.repeat(np.arange(len(pp)), counts)
    cust = _draw_customers(rng, config, pp, owner)
    keep_out = np.vstack([pp, np.array([depot])])
    rects = _place_obstacles(rng, config, pp, cust, owner, keep_out)
    polygons = [_rect_polygon(r) for r in rects]
    cust = _fix_customers(rng, config, pp, cust, owner, rects, FlightGeometry(polygons))
    coef = np.clip(rng.normal(1.0, config.reward_cv, size=len(cust)), 0.0, None)
    rewards = np.round(config.reward_base * coef, 2)
    instance = _assemble(config, seed, depot, pp, owner, cust, rewards, polygons)
    check_reachable(instance)
    return instance


def _check_seed(seed: int) -> None:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"must be a non-negative integer, got {seed!r}", field="seed")


def _assemble(
    config: GeneratorConfig,
    seed: int,
    depot: Point,
    pp: np.ndarray,
    owner: np.ndarray,
    cust: np.ndarray,
    rewards: np.ndarray,
    polygons: list[tuple[Point, ...]],
) -> Instance:
    """The instance of the drawn points (its constructor checks the invariants)."""
    pids = [f"p{i}" for i in range(len(pp))]
    homes = [pids[o] if config.fixed_parking else None for o in owner.tolist()]
    rows = zip(cust.tolist(), rewards.tolist(), homes, strict=True)
    return Instance(
        name=f"{config.name}-s{seed}",
        trucks=tuple(
            Truck(f"t{i}", depot, depot, config.drones_per_truck) for i in range(config.trucks)
        ),
        parking_points=tuple(
            ParkingPoint(pid, x, y) for pid, (x, y) in zip(pids, pp.tolist(), strict=True)
        ),
        customers=tuple(
            Customer(f"c{k}", x, y, r, home) for k, ((x, y), r, home) in enumerate(rows)
        ),
        obstacles=tuple(Obstacle(f"o{i}", poly) for i, poly in enumerate(polygons)),
        truck_speed_kmh=config.truck_speed_kmh,
        drone=DroneSpec(config.drone_speed_kmh, config.max_flight_min, config.handling_min),
        reward_decay_horizon_min=config.horizon_min,
        balance_tolerance=config.balance_tolerance,
        objective=config.objective,
    )


def _place_parking(rng: np.random.Generator, c: GeneratorConfig) -> np.ndarray:
    """Dart throwing: uniform candidates kept when at least the separation from the others.

    When candidates keep failing the separation shrinks by 10 %, so dense configs finish.
    """
    n = c.parking_points
    margin = min(0.5, 0.05 * c.area_km)
    lo, hi = margin, c.area_km - margin
    sep = c.min_separation_km if c.min_separation_km is not None else 0.5 * (hi - lo) / math.sqrt(n)
    pts = np.empty((n, 2))
    k = fails = 0
    while k < n:
        for cand in np.round(rng.uniform(lo, hi, size=(256, 2)), _DECIMALS):
            if k and np.min(np.hypot(*(pts[:k] - cand).T)) < sep:
                fails += 1
                if fails > 50 + 10 * n:
                    sep, fails = 0.9 * sep, 0
                continue
            pts[k] = cand
            k += 1
            if k == n:
                break
    return pts


def _draw_customers(
    rng: np.random.Generator, c: GeneratorConfig, pp: np.ndarray, owner: np.ndarray
) -> np.ndarray:
    """Normal offsets from each customer's parking point, redrawn until inside the area."""
    out = np.empty((len(owner), 2))
    todo = np.arange(len(owner))
    for _ in range(_MAX_ROUNDS):
        if len(todo) == 0:
            return out
        out[todo] = np.round(
            pp[owner[todo]] + rng.normal(0.0, c.sigma_km, (len(todo), 2)), _DECIMALS
        )
        inside = np.all((out[todo] >= 0.0) & (out[todo] <= c.area_km), axis=1)
        todo = todo[~inside]
    raise InputError(
        "cannot place customers inside the area (sigma_km too large?)", field="sigma_km"
    )


def _in_rects(pts: np.ndarray, rects: np.ndarray, pad: float) -> np.ndarray:
    """Per point, whether it lies in any rectangle ``[x0, y0, x1, y1]`` grown by ``pad``."""
    if len(rects) == 0 or len(pts) == 0:
        return np.zeros(len(pts), dtype=bool)
    x, y = pts[:, 0:1], pts[:, 1:2]
    r = rects.T[:, None, :]
    hit = (x > r[0] - pad) & (x < r[2] + pad) & (y > r[1] - pad) & (y < r[3] + pad)
    return np.asarray(hit.any(axis=1))


def _place_obstacles(
    rng: np.random.Generator,
    c: GeneratorConfig,
    pp: np.ndarray,
    cust: np.ndarray,
    owner: np.ndarray,
    keep_out: np.ndarray,
) -> np.ndarray:
    """Rectangles ``[x0, y0, x1, y1]``; "near" ones straddle a parking point's sortie line."""
    n_near = round(c.near_obstacle_fraction * c.obstacles)
    dist = np.hypot(*(cust - pp[owner]).T) if len(cust) else np.zeros(0)
    far = np.flatnonzero((dist >= 2.5 * c.obstacle_size_km[0]) & (dist <= c.max_flight_km))
    rects = np.empty((0, 4))
    for i in range(c.obstacles):
        for attempt in range(1000):
            w, h = rng.uniform(*c.obstacle_size_km, size=2) * (0.97 ** (attempt // 50))
            anchor = -1
            if i < n_near and len(far) and attempt < 500:
                anchor = int(far[rng.integers(len(far))])
                t = rng.uniform(0.35, 0.65)
                centre = pp[owner[anchor]] + t * (cust[anchor] - pp[owner[anchor]])
            else:
                centre = rng.uniform(0.0, c.area_km, size=2)
            rect = np.round(
                [centre[0] - w / 2, centre[1] - h / 2, centre[0] + w / 2, centre[1] + h / 2],
                _DECIMALS,
            )
            if rect[0] < 0 or rect[1] < 0 or rect[2] > c.area_km or rect[3] > c.area_km:
                continue
            if _in_rects(keep_out, rect[None, :], _PARKING_CLEARANCE_KM).any():
                continue
            if (
                anchor >= 0
                and _in_rects(cust[anchor : anchor + 1], rect[None, :], _WALL_CLEARANCE_KM)[0]
            ):
                continue
            if len(rects) and _overlaps(rect, rects, 2 * _WALL_CLEARANCE_KM):
                continue
            rects = np.vstack([rects, rect])
            break
        else:
            raise InputError(f"cannot place building {i} (area too crowded)", field="obstacles")
    return rects


def _overlaps(rect: np.ndarray, rects: np.ndarray, gap: float) -> bool:
    return bool(
        np.any(
            (rect[0] < rects[:, 2] + gap)
            & (rects[:, 0] < rect[2] + gap)
            & (rect[1] < rects[:, 3] + gap)
            & (rects[:, 1] < rect[3] + gap)
        )
    )


def _rect_polygon(r: np.ndarray) -> tuple[Point, ...]:
    x0, y0, x1, y1 = (float(v) for v in r)
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


def _fix_customers(
    rng: np.random.Generator,
    c: GeneratorConfig,
    pp: np.ndarray,
    cust: np.ndarray,
    owner: np.ndarray,
    rects: np.ndarray,
    geo: FlightGeometry,
) -> np.ndarray:
    """Redraw customers inside a building, outside the area or out of drone range."""
    cust = cust.copy()
    limit = c.max_flight_km
    todo = np.arange(len(cust))
    for _ in range(_MAX_ROUNDS):
        pts, home = cust[todo], pp[owner[todo]]
        ok = np.all((pts >= 0.0) & (pts <= c.area_km), axis=1)
        ok &= ~_in_rects(pts, rects, _WALL_CLEARANCE_KM)
        ok &= np.hypot(*(pts - home).T) <= limit
        blocked = np.flatnonzero(ok)[~geo.segments_clear(home[ok], pts[ok])]
        for j in blocked:  # only sorties whose straight line is blocked need a search
            ok[j] = geo.distance(tuple(home[j]), tuple(pts[j])) <= limit  # type: ignore[arg-type]
        todo = todo[~ok]
        if len(todo) == 0:
            return cust
        cust[todo] = np.round(
            pp[owner[todo]] + rng.normal(0.0, c.sigma_km, (len(todo), 2)), _DECIMALS
        )
    raise InputError(
        f"cannot place customer c{int(todo[0])} within drone range outside buildings",
        field="customers_per_stop",
    )
