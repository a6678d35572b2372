"""Scale check: 1,000 parking points and 5,000 customers, solved within 120 s (by hand).

    .venv/bin/python benchmarks/bench_scale.py --method heuristic --time-limit 100

Generates the instance (paper-l setting, 5 customers per stop, 5 trucks), then times
everything a user waits for: planning data (customer assignment, obstacle-aware flight
times), the solve, and the evaluator's re-scoring.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from planner.instances.generate import generate, preset_config
from planner.planning.plan_data import plan_data
from planner.solvers import solve


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="heuristic")
    ap.add_argument("--time-limit", type=float, default=100.0)
    ap.add_argument("--parking-points", type=int, default=1000)
    ap.add_argument("--trucks", type=int, default=5)
    args = ap.parse_args()
    cfg = dataclasses.replace(
        preset_config("paper-l"),
        name="scale",
        parking_points=args.parking_points,
        customers_per_stop=(5, 5),
        trucks=args.trucks,
        obstacles=20,
    )
    t0 = time.perf_counter()
    inst = generate(cfg, 0)
    t1 = time.perf_counter()
    plan_data(inst)
    t2 = time.perf_counter()
    result = solve(inst, args.method, time_limit=args.time_limit, seed=0)
    t3 = time.perf_counter()
    ev = result.evaluation
    print(
        f"{len(inst.parking_points)} parking points, {len(inst.customers)} customers, "
        f"{len(inst.trucks)} trucks: generate {t1 - t0:.1f} s, planning data {t2 - t1:.1f} s, "
        f"{args.method} {t3 - t2:.1f} s (incl. evaluation); planning+solve {t3 - t1:.1f} s; "
        f"feasible {ev.feasible}, score {ev.score:.2f}, served {ev.served}, "
        f"balance {ev.balance_ratio:.3f}, iterations {result.iterations}"
    )


if __name__ == "__main__":
    main()
