"""MIP benchmarks (run by hand): time to proven optimality vs size, and mip vs greedy.

Usage::

    .venv/bin/python benchmarks/bench_mip.py [--sizes 4,6,8,10,12,14] [--seeds 3]
        [--limit 60] [--scores] [--cp-sat-only] [--tolerance 0.3]

Part 1 generates ``paper-s`` instances with ``parking_points`` replaced (two trucks, two
drones each, 2-4 customers per stop) and solves each with ``time_limit=limit``; it prints
the median time to proven optimality per size (a run that does not prove counts as the
limit), which part proved it (``DP``: the subset DP alone; ``CP-SAT``: CP-SAT, with the
DP's cap unless ``--cp-sat-only`` switches the DP off; ``split``: the DP's exact split
search, when the balance binds) and stops growing once no seed of a size was proved.
``--tolerance`` replaces the instances' balance tolerance (0.3) to make the balance bind.
Part 2 (``--scores``) runs greedy, mip at 10 s and mip at 60 s on ``instances/paper-{s,m,l}.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import subprocess
import time
from pathlib import Path

from planner.instances.generate import generate, preset_config
from planner.io.json_io import load_instance
from planner.solvers.greedy import solve_greedy
from planner.solvers.mip.solver import solve_mip
from planner.solvers.result import Status

ROOT = Path(__file__).resolve().parents[1]


def size_table(
    sizes: list[int],
    seeds: int,
    limit: float,
    cp_sat_only: bool = False,
    tolerance: float | None = None,
) -> None:
    print("| parking points | customers (per seed) | proved | by | median s | times s | gaps % |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    params = {"subsets": not cp_sat_only}
    for n in sizes:
        config = dataclasses.replace(preset_config("paper-s"), parking_points=n)
        times, customers, gaps, by, proved = [], [], [], [], 0
        for seed in range(seeds):
            inst = generate(config, seed)
            if tolerance is not None:
                inst = dataclasses.replace(inst, balance_tolerance=tolerance)
            customers.append(len(inst.customers))
            start = time.perf_counter()
            res = solve_mip(inst, time_limit=limit, seed=0, params=params)
            took = time.perf_counter() - start
            ok = res.status is Status.OPTIMAL
            proved += ok
            times.append(took if ok else limit)
            gaps.append(100 * (res.gap or 0.0))
            dp = res.info.get("subsets", {}).get("proved", False)
            split = res.info.get("splits", {}).get("proved", False)
            by.append("-" if not ok else "DP" if dp else "split" if split else "CP-SAT")
        med = statistics.median(times)
        cust = "/".join(map(str, customers))
        shown = ", ".join(f"{t:.1f}" for t in times)
        gap = ", ".join(f"{g:.2f}" for g in gaps)
        row = f"| {n} | {cust} | {proved}/{seeds} | {', '.join(by)} | {med:.1f} | {shown} | {gap} |"
        print(row, flush=True)
        if proved == 0:
            break


def score_table() -> None:
    print("| instance | greedy | mip 10 s | bound 10 s | mip 60 s | bound 60 s | status 60 s |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name in ("paper-s", "paper-m", "paper-l"):
        inst = load_instance(ROOT / "instances" / f"{name}.json")
        g = solve_greedy(inst, time_limit=10, seed=0)
        a = solve_mip(inst, time_limit=10, seed=0)
        b = solve_mip(inst, time_limit=60, seed=0)
        print(
            f"| {name} | {g.score:.3f} | {a.score:.3f} | {a.bound:.3f} | {b.score:.3f} "
            f"| {b.bound:.3f} | {b.status.value} |",
            flush=True,
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", default="4,6,8,10,12,14")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--limit", type=float, default=60.0)
    ap.add_argument("--scores", action="store_true")
    ap.add_argument("--no-sizes", action="store_true")
    ap.add_argument("--cp-sat-only", action="store_true", help="switch the subset DP off")
    ap.add_argument("--tolerance", type=float, default=None, help="balance tolerance")
    args = ap.parse_args()
    date = subprocess.run(["date", "-u"], capture_output=True, text=True).stdout.strip()
    print(f"machine: 2-core CPU (shared); date: {date}\n")
    if not args.no_sizes:
        sizes = [int(s) for s in args.sizes.split(",")]
        size_table(sizes, args.seeds, args.limit, args.cp_sat_only, args.tolerance)
        print()
    if args.scores:
        score_table()


if __name__ == "__main__":
    main()
