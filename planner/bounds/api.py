"""``upper_bound``: a proven upper bound on the best score of any feasible plan.

Method (``docs/bounds.md``): every stop gets a few relaxed (duration, value) levels
(:mod:`planner.bounds.stops`); a time-indexed DP with ng-memory prices relaxed routes
(:mod:`planner.bounds.kernel`, :mod:`planner.bounds.routes`); column generation picks
the multipliers of "each stop is visited once" and of the makespan, and the lowest
Lagrangian value is the bound (:mod:`planner.bounds.lagrange`). The time balance is
dropped (a relaxation: every feasible plan stays allowed). Flight time is at least the
shortest sorties'. Free customers (no fixed parking point) may be served from any stop:
they are left out of the stops, which only shortens them, and each is bounded alone by
its earliest possible delivery.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.bounds.lagrange import Master, column_generation
from planner.bounds.routes import (
    Grid,
    TruckGrid,
    Walk,
    grid_walk,
    ng_moves,
    sweep_routes,
    truck_grid,
)
from planner.bounds.stops import StopBound, stop_bound
from planner.model.instance import Instance
from planner.planning.plan_data import PlanData, plan_data

#: Bucket width (min) the grid aims at, and the most buckets it uses.
TARGET_DELTA_MIN = 0.02
MAX_BUCKETS = 6000
#: From this time limit (s) on, the grid may be this much finer (slower, tighter).
FINE_FROM_S = 40.0
FINE_BUCKETS = 10000
#: ng-memory size (the stop and its nearest others), and the size from FINE_FROM_S on.
NG_SIZE = 4
FINE_NG_SIZE = 6
#: Share of the time limit for the stops' makespan bounds, and the cap per stop (s).
STOP_SHARE = 0.25
STOP_CAP_S = 2.0
#: Rotations of the sweep that seeds the master.
SWEEP_TURNS = 8
#: Safety added to the bound against floating-point noise (relative and absolute).
FLOAT_SLACK = 1e-9


@dataclass(frozen=True)
class BoundResult:
    """An upper bound on the optimal score, how it was obtained, and its numbers."""

    bound: float
    method: str
    details: dict[str, Any] = field(default_factory=dict)


def upper_bound(
    instance: Instance,
    time_limit: float = 10.0,
    seed: int = 0,
    *,
    ng_size: int | None = None,
    max_buckets: int | None = None,
) -> BoundResult:
    """A valid upper bound on the score of every feasible plan of ``instance``.

    Any stop schedule, padding and longer flight is covered; the bound improves with
    ``time_limit`` (seconds, wall clock) and never depends on ``seed`` for validity.
    ``ng_size`` (ng-memory) and ``max_buckets`` (time grid) default by the time limit:
    finer from ``FINE_FROM_S`` seconds on.
    """
    del seed  # deterministic; kept for the solvers' signature
    started = time.perf_counter()
    deadline = started + max(0.0, time_limit)
    data = plan_data(instance)
    w = instance.objective
    fixed, free_value, free_flight = _customers(instance, data)
    n_p, n_v = data.n_parking, data.n_trucks
    flight = float(sum(np.sum(f) for f, _ in fixed)) + free_flight
    constant = free_value - w.flight_time * flight
    if n_p == 0:
        return BoundResult(
            constant - w.makespan * float(data.start_end.max()), "empty", {"stops": 0}
        )
    per_stop = min(STOP_CAP_S, STOP_SHARE * time_limit / max(1, n_p * len(set(data.drones))))
    first_bounds = _stop_bounds(instance, data, fixed, per_stop, clip_from=math.inf)
    sink = _sink_time(data, first_bounds)
    bounds = _stop_bounds(instance, data, fixed, per_stop, clip_from=sink, cached=first_bounds)
    fine = time_limit >= FINE_FROM_S
    if max_buckets is None:
        max_buckets = FINE_BUCKETS if fine else MAX_BUCKETS
    if ng_size is None:
        ng_size = FINE_NG_SIZE if fine else NG_SIZE
    n_t = max(1, min(max_buckets, math.ceil(sink / TARGET_DELTA_MIN)))
    delta = sink / n_t
    trucks = tuple(_truck(data, bounds, v, delta, n_t) for v in range(n_v))
    grid = Grid(delta, n_t, ng_moves(data.travel, ng_size), trucks)
    penalty = 10.0 * (1.0 + sum(float(np.abs(t.value[0]).max()) for t in trucks))
    master = Master(n_p, w.makespan, penalty, _first_walks(instance, data, grid))
    prepared = time.perf_counter() - started
    relaxed, info = column_generation(grid, master, deadline)
    bound = relaxed + constant
    bound += FLOAT_SLACK * (1.0 + abs(bound))
    details = dict(info) | {
        "seconds": time.perf_counter() - started,
        "bucket_min": delta,
        "sink_min": sink,
        "ng_size": ng_size,
        "stop_seconds": per_stop,
        "setup_seconds": prepared,
    }
    return BoundResult(bound, "lagrangian-ng-time-indexed", details)


def _customers(
    instance: Instance, data: PlanData
) -> tuple[list[tuple[np.ndarray, np.ndarray]], float, float]:
    """Fixed jobs per stop (flights, rewards); free customers' value and flight bounds."""
    fixed: list[tuple[list[float], list[float]]] = [([], []) for _ in range(data.n_parking)]
    w = instance.objective
    h = instance.drone.handling_min
    horizon = instance.reward_decay_horizon_min
    free_value = 0.0
    free_flight = 0.0
    for c in instance.customers:
        if c.parking_point is not None:
            p = instance.parking_index[c.parking_point]
            fixed[p][0].append(instance.shortest_flight_min(c.parking_point, c.id))
            fixed[p][1].append(c.reward)
            continue
        flights = np.array(
            [instance.shortest_flight_min(pp.id, c.id) for pp in instance.parking_points]
        )
        if not len(flights) or not np.isfinite(flights.min()):
            continue  # served by no plan: the plan is infeasible, the bound stays valid
        free_flight += float(flights.min())
        early = float(np.min(data.from_start.min(axis=0) + h + flights / 2.0))
        free_value += w.reward * c.reward * max(0.0, 1.0 - early / horizon)
        free_value -= w.delivery_time * early
    return [(np.array(f), np.array(r)) for f, r in fixed], free_value, free_flight


def _stop_bounds(
    instance: Instance,
    data: PlanData,
    fixed: list[tuple[np.ndarray, np.ndarray]],
    per_stop: float,
    clip_from: float,
    cached: dict[tuple[int, int], StopBound] | None = None,
) -> dict[tuple[int, int], StopBound]:
    """Levels of every stop for every drone count in the fleet."""
    w = instance.objective
    out = {}
    for d in sorted({int(x) for x in data.drones}):
        for p, (flight, reward) in enumerate(fixed):
            known = None if cached is None else float(cached[(d, p)].durations[0])
            out[(d, p)] = stop_bound(
                flight,
                reward,
                instance.drone.handling_min,
                d,
                (w.reward, w.delivery_time),
                instance.reward_decay_horizon_min,
                clip_from,
                per_stop,
                makespan=known,
            )
    return out


def _sink_time(data: PlanData, bounds: dict[tuple[int, int], StopBound]) -> float:
    """Where the time grid ends: twice an even share of the least work per truck.

    Any value is valid (later arrivals go to the sink); this one keeps the relaxed
    routes of a good plan inside the grid.
    """
    n_p = data.n_parking
    durs = [min(b.durations[0] for (d, q), b in bounds.items() if q == p) for p in range(n_p)]
    into = [
        min(
            float(data.from_start[:, p].min()),
            *(float(data.travel[q, p]) for q in range(n_p) if q != p),
        )
        for p in range(n_p)
    ]
    share = (sum(durs) + sum(into)) / max(1, data.n_trucks)
    out = float(data.to_end.max()) + float(data.from_start.max())
    return max(1.0, 2.0 * share + out)


def _truck(
    data: PlanData, bounds: dict[tuple[int, int], StopBound], v: int, delta: float, n_t: int
) -> TruckGrid:
    d = int(data.drones[v])
    return truck_grid(
        [bounds[(d, p)] for p in range(data.n_parking)],
        data.travel,
        data.from_start[v],
        data.to_end[v],
        float(data.start_end[v]),
        delta,
        n_t,
    )


def _first_walks(instance: Instance, data: PlanData, grid: Grid) -> list[list[Walk]]:
    """The empty route of every truck (keeps the master feasible) and sweep routes.

    The sweep routes only give the first duals a sensible scale; they need not be good.
    """
    walks = [[Walk((), 0.0, t.empty_min)] for t in grid.trucks]
    xy = np.array([p.xy for p in instance.parking_points], dtype=float)
    centre = np.array([t.start for t in instance.trucks], dtype=float).mean(axis=0)
    for sectors in sweep_routes(xy, centre, data.n_trucks, SWEEP_TURNS):
        for v, stops in enumerate(sectors):
            walks[v].append(grid_walk(grid, v, tuple(stops)))
    return walks
