"""Shared helpers of the tests: paths, hand-built instances and stops, a brute-force optimum.

Tests import these from here, never from another test module. The brute force
enumerates every assignment of parking points to trucks, every visiting order and every
stop schedule, builds each plan with :func:`planner.planning.plan_data.build_solution`
and scores it with :func:`planner.evaluation.evaluator.evaluate`: exponential, tiny
instances only, and independent of the MIP.
"""

from __future__ import annotations

import dataclasses
import itertools
import random
from collections.abc import Iterator
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import Any

from planner.evaluation.evaluator import evaluate
from planner.instances.generate import generate, preset_config
from planner.model.instance import (
    Customer,
    DroneSpec,
    Instance,
    Objective,
    Obstacle,
    ParkingPoint,
    Truck,
)
from planner.model.solution import Route, Solution, Sortie
from planner.model.validation import validate_instance
from planner.planning.plan_data import build_solution, plan_data
from planner.planning.scheduling import Queues
from rl.sim.config import RewardConfig

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
#: The worked example of docs/model.md: instance, solution and expected evaluation.
WORKED = DATA / "worked_example"
#: Small TSPLIB instances and their optimal tour lengths.
TSPLIB = DATA / "tsplib"

WALL = Obstacle("wall", ((2.0, -1.0), (4.0, -1.0), (4.0, 1.0), (2.0, 1.0)))


def line_instance(**changes: object) -> Instance:
    """One truck on a line: start (0,0), stops p0 (3,0) and p1 (6,0), end (0,0).

    Truck 60 km/h (1 min per km), drone 60 km/h, handling 1 min; customers c0, c1 at
    p0 (1 km and 2 km north) and c2 at p1 (0.5 km north).
    """
    base = Instance(
        name="line",
        trucks=(Truck("t0", (0.0, 0.0), (0.0, 0.0), 1),),
        parking_points=(ParkingPoint("p0", 3.0, 0.0), ParkingPoint("p1", 6.0, 0.0)),
        customers=(
            Customer("c0", 3.0, 1.0, 10.0, "p0"),
            Customer("c1", 3.0, 2.0, 20.0, "p0"),
            Customer("c2", 6.0, 0.5, 30.0, "p1"),
        ),
        obstacles=(),
        truck_speed_kmh=60.0,
        drone=DroneSpec(speed_kmh=60.0, max_flight_min=30.0, handling_min=1.0),
        reward_decay_horizon_min=100.0,
        balance_tolerance=None,
        objective=Objective(),
    )
    return replace(base, **changes)  # type: ignore[arg-type]


def plan(*sorties: Sortie, stops: tuple[str, ...] = ("p0", "p1")) -> Solution:
    """A one-truck plan on :func:`line_instance` visiting ``stops`` with ``sorties``."""
    return Solution("line", "test", (Route("t0", stops),), tuple(sorties))


#: Only the term under test is non-zero.
QUIET = RewardConfig(
    approach_per_km=0.0, step_cost=0.0, proximity=0.0, collision=0.0, obstacle=0.0,
    redundant_visit=0.0, battery_loss=0.0, unreturned=0.0,
)  # fmt: skip


def all_schedules(n: int, drones: int) -> list[Queues]:
    """Every schedule of ``n`` jobs on ``drones`` drones (queues in drone order)."""
    out: set[Queues] = set()
    for labels in itertools.product(range(drones), repeat=n):
        blocks = [[k for k in range(n) if labels[k] == d] for d in range(drones)]
        for orders in itertools.product(*(itertools.permutations(b) for b in blocks)):
            full = sorted(tuple(o) for o in orders if o)
            out.add(tuple(full) + ((),) * (drones - len(full)))
    return sorted(out)


def _route_sets(n_p: int, n_v: int) -> Iterator[tuple[tuple[int, ...], ...]]:
    for owner in itertools.product(range(n_v), repeat=n_p):
        groups = [[p for p in range(n_p) if owner[p] == v] for v in range(n_v)]
        yield from itertools.product(*(itertools.permutations(g) for g in groups))


def brute_force(instance: Instance) -> tuple[float | None, Solution | None]:
    """Best feasible score and plan over all plans with shortest-path sorties.

    Returns ``(None, None)`` when no plan meets the time balance.
    """
    data = plan_data(instance)
    cache: dict[tuple[int, int], list[Queues]] = {}
    best: tuple[float, Solution] | None = None
    for routes in _route_sets(data.n_parking, data.n_trucks):
        keys = [(v, p) for v, r in enumerate(routes) for p in r]
        options = []
        for v, p in keys:
            ck = (int(data.drones[v]), len(data.stops[p].customers))
            if ck not in cache:
                cache[ck] = all_schedules(ck[1], ck[0])
            options.append(cache[ck])
        for pick in itertools.product(*options):
            sol = build_solution(
                data, routes, method="brute", schedules=dict(zip(keys, pick, strict=True))
            )
            ev = evaluate(instance, sol)
            if ev.feasible and (best is None or ev.score > best[0]):
                best = (ev.score, sol)
    return (None, None) if best is None else best


def tiny_instance(
    seed: int,
    *,
    parking: int = 3,
    customers: tuple[int, int] = (1, 2),
    trucks: tuple[tuple[tuple[float, float], tuple[float, float], int], ...] = (
        ((0.0, 0.0), (0.0, 0.0), 1),
        ((0.0, 0.0), (0.0, 0.0), 2),
    ),
    objective: Objective | None = None,
    horizon: float = 480.0,
    balance: float | None = 0.3,
    road_factor: float = 1.0,
    free_customers: bool = False,
) -> Instance:
    """A small random instance (deterministic in ``seed``), validated."""
    import numpy as np

    rng = np.random.default_rng(seed)
    pps = []
    custs = []
    for i in range(parking):
        x, y = (float(v) for v in np.round(rng.uniform(0.5, 6.0, 2), 3))
        pps.append(ParkingPoint(f"p{i}", x, y))
        for _ in range(int(rng.integers(customers[0], customers[1] + 1))):
            dx, dy = (float(v) for v in np.round(rng.uniform(-1.2, 1.2, 2), 3))
            reward = float(np.round(rng.uniform(5, 15), 2))
            owner = None if free_customers and len(custs) % 2 else f"p{i}"
            custs.append(Customer(f"c{len(custs)}", x + dx, y + dy, reward, owner))
    inst = Instance(
        name=f"tiny-{seed}",
        trucks=tuple(Truck(f"t{v}", s, e, d) for v, (s, e, d) in enumerate(trucks)),
        parking_points=tuple(pps),
        customers=tuple(custs),
        truck_speed_kmh=30.0,
        road_factor=road_factor,
        drone=DroneSpec(speed_kmh=50.0, max_flight_min=12.0, handling_min=1.0),
        reward_decay_horizon_min=horizon,
        balance_tolerance=balance,
        objective=objective or Objective(),
    )
    validate_instance(inst)
    return inst


def run_planner(*args: str | Path) -> Any:
    """``planner ARGS...`` in a fresh interpreter (a ``subprocess.CompletedProcess`` with
    text output), run from the repository root."""
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "planner.cli.main", *map(str, args)],
        capture_output=True, text=True, cwd=ROOT, timeout=300,
    )  # fmt: skip


def random_fleet(rng: Any) -> tuple[tuple[Any, ...], Any]:
    """One or two random trucks ``(start, end, drones)`` in a 6 km square and objective
    weights (each kept with probability 0.6, rounded to 0.01), drawn from ``rng``."""
    import numpy as np

    trucks = tuple(
        (
            (float(rng.uniform(0, 6)), float(rng.uniform(0, 6))),
            (float(rng.uniform(0, 6)), float(rng.uniform(0, 6))),
            int(rng.integers(1, 4)),
        )
        for _ in range(int(rng.integers(1, 3)))
    )
    weights = np.round(rng.uniform(0, 1, 4) * (rng.uniform(size=4) < 0.6), 2)
    return trucks, weights


def stress(seconds: float, seed: int = 0) -> tuple[int, list[str]]:
    """Random MIP-vs-brute-force comparisons for ``seconds``; returns (cases, failures)."""
    import time

    import numpy as np

    from planner.solvers.mip.bound import relaxation_bound
    from planner.solvers.mip.solver import solve_mip

    rng = np.random.default_rng(seed)
    started = time.perf_counter()
    cases, bad = 0, []
    while time.perf_counter() - started < seconds:
        n_p = int(rng.integers(2, 5))
        trucks, weights = random_fleet(rng)
        obj = Objective(*(float(x) for x in weights)) if weights.any() else Objective()
        inst = tiny_instance(
            int(rng.integers(1000)),
            parking=n_p,
            customers=(1, 3 if n_p <= 3 else 2),
            trucks=trucks,
            objective=obj,
            horizon=float(rng.choice([15, 25, 40, 480])),
            balance=[None, 0.0, 0.05, 0.2, 0.3][int(rng.integers(5))],
            road_factor=float(rng.choice([1.0, 1.4])),
            free_customers=bool(rng.integers(2)),
        )
        best, _ = brute_force(inst)
        res = solve_mip(inst, time_limit=20, seed=0)
        cases += 1
        if best is None:
            ok = res.status.value == "INFEASIBLE"
        else:
            tol = 1e-6 * max(1.0, abs(best))
            ok = (
                res.status.value == "OPTIMAL"
                and abs(res.score - best) <= tol
                and abs(res.claimed_score - res.score) <= tol
                and res.bound is not None
                and res.bound >= best - 1e-9
                and relaxation_bound(plan_data(inst)) >= best - 1e-9
            )
        if not ok:
            bad.append(f"{inst.name}: brute {best} mip {res.score} {res.status.value}")
    return cases, bad


if __name__ == "__main__":  # python -m tests.planner.brute_force SECONDS [SEED]
    import sys

    n, failures = stress(float(sys.argv[1]), int(sys.argv[2]) if len(sys.argv) > 2 else 0)
    print(f"{n} cases, {len(failures)} failures", *failures, sep="\n")


@cache
def routing_instance(kind: str) -> Instance:
    """14 paper-m-like parking points, 3 trucks; ``mixed``: mixed drones, short horizon."""
    base = generate(dataclasses.replace(preset_config("paper-m"), parking_points=14, trucks=3), 3)
    if kind == "plain":
        return base
    # Mixed drone counts, a short horizon (many rewards decay to 0: breakpoints crossed),
    # and every objective term switched on.
    trucks = tuple(
        dataclasses.replace(t, drones=d) for t, d in zip(base.trucks, (1, 3, 4), strict=True)
    )
    return dataclasses.replace(
        base,
        trucks=trucks,
        reward_decay_horizon_min=90.0,
        objective=Objective(reward=1.0, delivery_time=0.03, makespan=0.7, flight_time=0.1),
    )


def random_routes(rng: random.Random, n_parking: int, n_trucks: int) -> list[list[int]]:
    """A random split of the parking points into ``n_trucks`` routes."""
    perm = list(range(n_parking))
    rng.shuffle(perm)
    cuts = sorted(rng.randint(0, n_parking) for _ in range(n_trucks - 1))
    bounds = [0, *cuts, n_parking]
    return [perm[a:b] for a, b in itertools.pairwise(bounds)]


def close(a: float, b: float) -> bool:
    """Equal to a relative 1e-9."""
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


def round_robin_plan(instance: Instance, method: str = "round-robin") -> Solution:
    """Parking points dealt to trucks in turn; each stop's customers dealt to its drones."""
    stops: dict[str, list[str]] = {t.id: [] for t in instance.trucks}
    owner: dict[str, str] = {}
    for i, p in enumerate(instance.parking_points):
        truck = instance.trucks[i % len(instance.trucks)].id
        stops[truck].append(p.id)
        owner[p.id] = truck
    sorties = []
    count: dict[str, int] = {}
    for c in instance.customers:
        assert c.parking_point is not None
        truck = owner[c.parking_point]
        drones = instance.trucks[instance.truck_index[truck]].drones
        k = count.get(c.parking_point, 0)
        count[c.parking_point] = k + 1
        sorties.append(Sortie(truck, k % drones, c.parking_point, c.id))
    routes = tuple(Route(t, tuple(s)) for t, s in stops.items())
    return Solution(instance.name, method, routes, tuple(sorties))
