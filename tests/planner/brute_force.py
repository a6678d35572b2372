"""A brute-force optimum for tiny instances, independent of the MIP (test helper).

Enumerates every assignment of parking points to trucks, every visiting order, and
every stop schedule (every split of a stop's customers into ordered drone queues),
builds each plan with :func:`planner.planning.plan_data.build_solution` and scores it with
:func:`planner.evaluation.evaluator.evaluate`. Exponential: tiny instances only.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

from planner.evaluation.evaluator import evaluate
from planner.model.instance import Customer, DroneSpec, Instance, Objective, ParkingPoint, Truck
from planner.model.solution import Solution
from planner.model.validation import validate_instance
from planner.planning.plan_data import build_solution, plan_data
from planner.planning.scheduling import Queues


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
        trucks = tuple(
            (
                (float(rng.uniform(0, 6)), float(rng.uniform(0, 6))),
                (float(rng.uniform(0, 6)), float(rng.uniform(0, 6))),
                int(rng.integers(1, 4)),
            )
            for _ in range(int(rng.integers(1, 3)))
        )
        weights = np.round(rng.uniform(0, 1, 4) * (rng.uniform(size=4) < 0.6), 2)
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
