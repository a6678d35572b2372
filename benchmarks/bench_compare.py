"""End-to-end comparison of all planners on the paper instances, and the --workers speed-up.

    .venv/bin/python benchmarks/bench_compare.py --out out/bench-compare

1. ``compare(paper-s, paper-m, paper-l; greedy, heuristic, mip, mcts, ortools, hybrid; seeds 0..2)``
   with the same time limit per run (default 10 s), written to ``OUT/full`` (resumable);
   the headline table (mean score per method and instance, the gap to the proven bound, gains over
   greedy and heuristic, RL flying vs shortest-path flying) is printed as Markdown.
2. The speed-up of ``workers=2`` over ``workers=1`` on a smaller batch (``OUT/speedup-*``,
   recomputed each time).

Numbers for ``docs/compare.md``; on a 2-core machine shared with other work they are noisy.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import shutil
import time
from pathlib import Path
from typing import Any

from planner.comparison import compare
from planner.comparison.statistics import summarize
from planner.solvers import SOLVERS

ROOT = Path(__file__).resolve().parents[1]
INSTANCES = [str(ROOT / "instances" / f"{n}.json") for n in ("paper-s", "paper-m", "paper-l")]
METHODS = ["greedy", "heuristic", "mip", "mcts", "ortools", "hybrid"]


def _available(methods: list[str]) -> list[str]:
    if "hybrid" not in SOLVERS:  # until the registry lists it (serial runs only)
        from planner.solvers.hybrid.solver import solve_hybrid

        SOLVERS["hybrid"] = solve_hybrid
    return [m for m in methods if m in SOLVERS]


def headline(rows: list[dict[str, Any]], bounds: dict[str, float]) -> str:
    """Markdown: mean score per instance and method, gains, gap to the proven bound."""
    lines = [
        "| instance | method | mean score ± sd | feasible | gain vs greedy % | "
        "gain vs heuristic % | gap to bound % | mean s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for s in summarize(rows, bounds):
        mean = {m.method: m.metrics["score"].mean for m in s.methods}
        for m in s.methods:
            st = m.metrics["score"]
            gains = []
            for ref in ("greedy", "heuristic"):
                base = mean.get(ref, math.nan)
                gains.append(f"{100 * (st.mean - base) / abs(base):+.2f}" if base == base else "—")
            lines.append(
                f"| {s.instance} | {m.method} | {st.mean:.2f} ± {st.sd:.2f} | "
                f"{m.feasible}/{m.runs} | {gains[0]} | {gains[1]} | {m.gap_bound_pct:.2f} | "
                f"{m.metrics['runtime_s'].mean:.1f} |"
            )
        lines.append(f"| {s.instance} | *proven upper bound* | {s.bound:.2f} | | | | | |")
    return "\n".join(lines)


def rl_cost(full: Path) -> str:
    """Markdown: RL-flown minutes vs shortest-path minutes of the hybrid runs."""
    lines = [
        "| instance | runs | RL sorties | fallbacks | RL extra flight % (mean) | "
        "flying broke balance |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for path in sorted((full / "solutions").glob("*__hybrid__*.json")):
        info = json.loads(path.read_text()).get("hybrid", {})
        lines.append(
            f"| {path.name.split('__')[0]} | 1 | {info.get('rl_sorties')} | "
            f"{info.get('fallbacks')} | {info.get('rl_extra_flight_pct', math.nan):.1f} | "
            f"{info.get('balance_broken_by_flying')} |"
        )
    return "\n".join(lines)


def rl_assign(time_limit: float, seeds: int) -> str:
    """Markdown: hybrid with the OR schedule's drone map vs the policy choosing drones."""
    from planner.io.json_io import load_instance
    from planner.solvers.hybrid.solver import solve_hybrid

    lines = [
        "| instance | seed | score, OR assignment | score, RL assignment | chosen |",
        "| --- | --- | --- | --- | --- |",
    ]
    for path in INSTANCES[:2]:
        inst = load_instance(path)
        for seed in range(seeds):
            res = solve_hybrid(inst, time_limit=time_limit, seed=seed, params={"rl_assign": True})
            a = res.info.get("assignment", {})
            lines.append(
                f"| {inst.name} | {seed} | {a.get('or_score', math.nan):.2f} | "
                f"{a.get('rl_score', math.nan):.2f} | {a.get('chosen', '—')} |"
            )
    return "\n".join(lines)


def speedup(out: Path, time_limit: float, methods: list[str]) -> dict[str, float]:
    """Wall seconds of one batch with 1 and with 2 workers."""
    batch = INSTANCES[:2]
    walls = {}
    for workers in (1, 2):
        folder = out / f"speedup-w{workers}"
        shutil.rmtree(folder, ignore_errors=True)
        t0 = time.perf_counter()
        compare(
            batch,
            methods,
            time_limit=time_limit,
            seeds=2,
            workers=workers,
            out_dir=folder,
            report=False,
            progress=False,
        )
        walls[f"workers={workers}"] = time.perf_counter() - t0
    walls["speedup"] = walls["workers=1"] / walls["workers=2"]
    return walls


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "out" / "bench-compare"))
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--speedup-time-limit", type=float, default=2.0)
    ap.add_argument("--skip-full", action="store_true")
    ap.add_argument("--skip-speedup", action="store_true")
    ap.add_argument("--skip-rl-assign", action="store_true")
    args = ap.parse_args()
    out = Path(args.out)
    native = set(SOLVERS)  # what worker processes will see
    methods = _available(METHODS)
    print(f"machine: {platform.platform()}, {platform.processor() or '?'}; methods {methods}")
    if not args.skip_full:
        t0 = time.perf_counter()
        res = compare(
            INSTANCES,
            methods,
            time_limit=args.time_limit,
            seeds=args.seeds,
            workers=args.workers,
            out_dir=out / "full",
        )
        wall = time.perf_counter() - t0
        print(f"\nfull: {res.computed} jobs computed, {res.reused} reused, {wall:.1f} s wall")
        print(headline(res.rows, res.bounds))
        print()
        print(rl_cost(out / "full"))
        feasible = [r["feasible"] for r in res.rows]
        print(f"\nfeasible runs: {sum(feasible)}/{len(feasible)}; report {res.files.get('html')}")
    if not args.skip_rl_assign:
        print("\nrl_assign (paper-s, paper-m):")
        print(rl_assign(args.time_limit, args.seeds))
    if not args.skip_speedup:
        par = [m for m in ("greedy", "heuristic", "hybrid") if m in native]
        walls = speedup(out, args.speedup_time_limit, par)
        print(
            f"\nspeed-up on paper-s + paper-m, {par}, 2 seeds, {args.speedup_time_limit:g} s: "
            + ", ".join(f"{k} {v:.2f}" for k, v in walls.items())
        )


if __name__ == "__main__":
    main()
