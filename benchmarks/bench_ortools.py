"""OR-Tools as a peer: ``-m ortools`` against ``-m heuristic`` and ``-m mcts`` (by hand).

    .venv/bin/python benchmarks/bench_ortools.py --out out/bench_ortools.json

Every method runs at the same time limit (default 10 s) on paper-m and paper-l with seeds
0, 1, 2, and once (seed 0) on two generated instances: ``gen-150`` and ``gen-300`` are
``planner generate --preset paper-l --parking-points N --trucks 3 --seed 1``. The runs are
sequential, in this process. Prints a markdown table (evaluator scores, their mean over
seeds, and the ratios of the ortools mean to the heuristic's and the mcts' means) and,
with ``--out``, writes every run as JSON.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import statistics
import time
from pathlib import Path
from typing import Any

from planner.instances.generate import generate, preset_config
from planner.io.json_io import load_instance
from planner.model.instance import Instance
from planner.solvers import solve

ROOT = Path(__file__).resolve().parents[1]
#: Column name -> (method, params). ``ortools+sched`` also chooses each stop's schedule for
#: its place in the route once the routes are fixed, as the heuristic and mcts do.
METHODS: dict[str, tuple[str, dict[str, Any]]] = {
    "ortools": ("ortools", {}),
    "ortools+sched": ("ortools", {"schedules": True}),
    "heuristic": ("heuristic", {}),
    "mcts": ("mcts", {}),
}


def instance(name: str) -> Instance:
    """A bundled instance, or ``gen-N``: the paper-l setting with N parking points, 3
    trucks, generator seed 1 (what ``planner generate`` writes for those options)."""
    if name.startswith("gen-"):
        config = dataclasses.replace(
            preset_config("paper-l"), parking_points=int(name.split("-")[1]), trucks=3
        )
        return generate(config, 1)
    return load_instance(ROOT / "instances" / f"{name}.json")


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Every method on every instance; each run's evaluator score, status and runtime."""
    cpu = platform.processor() or platform.machine()
    out: dict[str, Any] = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}",
        "time_limit": args.time_limit,
        "runs": [],
    }
    for name in args.instances:
        inst = instance(name)
        seeds = args.seeds[:1] if name.startswith("gen-") else args.seeds
        for column, (method, params) in {"greedy": ("greedy", {}), **METHODS}.items():
            for seed in seeds if method != "greedy" else (0,):
                r = solve(inst, method, time_limit=args.time_limit, seed=seed, params=params)
                row = {
                    "instance": name,
                    "method": column,
                    "seed": seed,
                    "score": r.score,
                    "status": r.status.value,
                    "runtime_s": round(r.runtime_s, 2),
                    "iterations": r.iterations,
                }
                out["runs"].append(row)
                print(json.dumps(row), flush=True)
    out["finished"] = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    return out


def table(results: dict[str, Any]) -> str:
    """Markdown: scores per seed and their mean, ortools' mean over the others' (with
    negative scores a ratio above 1 is worse) and its signed gap to the better of the
    two, in % of that one's absolute value."""
    runs = results["runs"]
    columns = ("greedy", *METHODS)
    lines = [
        "| instance | " + " | ".join(columns) + " | ortools / heuristic | ortools / mcts | "
        "ortools vs the better, % |",
        "| --- " * (len(columns) + 4) + "|",
    ]
    for name in dict.fromkeys(r["instance"] for r in runs):
        scores = {
            m: [r["score"] for r in runs if r["instance"] == name and r["method"] == m]
            for m in columns
        }
        mean = {m: statistics.fmean(s) if s else math.nan for m, s in scores.items()}
        cells = [
            "—"
            if not s
            else f"{mean[m]:.2f}" + (f" ({', '.join(f'{x:.2f}' for x in s)})" if len(s) > 1 else "")
            for m, s in scores.items()
        ]
        ratios = [f"{mean['ortools'] / mean[m]:.4f}" for m in ("heuristic", "mcts")]
        better = max(mean["heuristic"], mean["mcts"])
        ratios.append(f"{100 * (mean['ortools'] - better) / abs(better):+.2f}")
        lines.append(f"| {name} | " + " | ".join(cells + ratios) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", nargs="+", default=["paper-m", "paper-l", "gen-150", "gen-300"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--out", type=Path, help="Write every run as JSON here.")
    ap.add_argument("--table", type=Path, help="Only print the table of an earlier --out.")
    args = ap.parse_args()
    if args.table is not None:
        print(table(json.loads(args.table.read_text())))
        return
    results = run(args)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, indent=1) + "\n")
    print(f"\n{results['date']} - {results['finished']}, {results['machine']}\n")
    print(table(results))


if __name__ == "__main__":
    main()
