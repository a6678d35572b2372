"""MCTS against the iterated local search (and OR-Tools) where search has not converged.

    .venv/bin/python benchmarks/bench_mcts_classes.py            # run (resumes), then the table
    .venv/bin/python benchmarks/bench_mcts_classes.py --table    # only the table of the rows

Four instance classes, made by :func:`planner.instances.generate` from the ``paper-m``
preset (what ``planner generate`` uses by default: 4 drones a truck, 4-12 customers a
stop) with ``parking_points``, ``trucks`` and the reward horizon ``horizon_min`` set as in
:data:`CLASSES`. In ``p150``, ``p300`` and ``p1000`` the horizon is scaled so that most
deliveries come before it; in ``p300-short`` (240 min) most come after it, so their
rewards are clipped at zero and choosing which stops to serve early is what matters. The
fraction of deliveries before the horizon is measured on every plan (``inside``).

Runs are paired: the instance seed is the run seed. Every run is one in-process
``planner.solvers.solve(method, instance, time_limit=T, seed=s)``, so the plan is scored by
the evaluator. Order: for each time limit, for each seed, for each class, heuristic, mcts
and (for the first ``--ortools-seeds`` seeds) ortools; then, for each limit, ortools on the
seeds up to ``--ortools-seeds-all``. An interrupted run loses at most the run in progress:
each finished run is appended as one JSON line to ``--rows``, and a rerun skips the runs
already there. The table gives per class and limit: the mean score of each
method, the mean paired difference mcts - heuristic with its 95 % t interval, the
Wilcoxon signed-rank and paired t p-values (scipy), wins / losses / ties of mcts, and
OR-Tools' mean over the mean of the better of ours on the same seeds, with its signed gap.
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
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import Any

from planner.instances.generate import generate, preset_config
from planner.model.instance import Instance
from planner.solvers import solve

ROOT = Path(__file__).resolve().parents[1]
ROWS = ROOT / "benchmarks" / "results" / "mcts_classes.jsonl"
#: Class name -> (parking points, trucks, reward horizon in minutes).
CLASSES: dict[str, tuple[int, int, float]] = {
    "p150": (150, 2, 720.0),
    "p300": (300, 3, 960.0),
    "p1000": (1000, 4, 2400.0),
    "p300-short": (300, 2, 240.0),
}
METHODS = ("heuristic", "mcts", "ortools")
#: Relative difference below which two scores count as a tie.
TIE_REL = 1e-9


@cache
def instance(name: str, seed: int) -> Instance:
    """The class's instance for ``seed`` (generated once per process)."""
    n, trucks, horizon = CLASSES[name]
    config = dataclasses.replace(
        preset_config("paper-m"),
        name=name,
        parking_points=n,
        trucks=trucks,
        horizon_min=horizon,
    )
    return generate(config, seed)


def load_rows(path: Path) -> list[dict[str, Any]]:
    """The rows written so far (a torn last line from an interrupted run is skipped)."""
    if not path.exists():
        return []
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return rows


def key(row: dict[str, Any]) -> tuple[str, str, float, int]:
    return row["class"], row["method"], float(row["time_limit"]), int(row["seed"])


def run_one(name: str, method: str, limit: float, seed: int) -> dict[str, Any]:
    """One whole-solver run and what the table needs of it."""
    inst = instance(name, seed)
    started = time.perf_counter()
    result = solve(inst, method, time_limit=limit, seed=seed)
    wall = time.perf_counter() - started
    times = result.evaluation.delivery_min.values()
    horizon = inst.reward_decay_horizon_min
    inside = sum(1 for t in times if t <= horizon) / max(len(times), 1)
    return {
        "class": name,
        "method": method,
        "time_limit": limit,
        "seed": seed,
        "score": result.score,
        "feasible": result.evaluation.feasible,
        "status": result.status.value,
        "iterations": result.iterations,
        "runtime_s": round(result.runtime_s, 2),
        "wall_s": round(wall, 2),
        "inside": round(inside, 4),
        "design": result.info.get("design"),
        "finished": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
        "machine": machine(),
        "load": round(os.getloadavg()[0], 2),
    }


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def plan(args: argparse.Namespace) -> list[tuple[str, str, float, int]]:
    """Every run in the order it is made: per limit, the paired heuristic and mcts runs and
    OR-Tools on the first ``--ortools-seeds`` seeds; then OR-Tools on the other seeds."""
    first, extra = [], []
    for limit in args.limits:
        for seed in range(args.seeds):
            for name in args.classes:
                for method in METHODS:
                    item = (name, method, float(limit), seed)
                    if method != "ortools" or seed < args.ortools_seeds:
                        first.append(item)
                    elif seed < args.ortools_seeds_all:
                        extra.append(item)
    return first + extra


def run(args: argparse.Namespace) -> None:
    """Make every planned run that ``args.rows`` does not hold yet, appending each."""
    done = {key(r) for r in load_rows(args.rows)}
    args.rows.parent.mkdir(parents=True, exist_ok=True)
    for name, method, limit, seed in plan(args):
        if (name, method, limit, seed) in done:
            continue
        row = run_one(name, method, limit, seed)
        with args.rows.open("a") as f:
            f.write(json.dumps(row) + "\n")
        print(json.dumps(row), flush=True)


def paired_stats(diffs: Sequence[float]) -> dict[str, float]:
    """Mean, 95 % t interval, Wilcoxon signed-rank and paired t p-values of ``diffs``."""
    from scipy import stats

    n = len(diffs)
    mean = statistics.fmean(diffs)
    if n < 2:
        return {"mean": mean, "lo": math.nan, "hi": math.nan, "p_w": math.nan, "p_t": math.nan}
    sd = statistics.stdev(diffs)
    half = float(stats.t.ppf(0.975, n - 1)) * sd / math.sqrt(n)
    nonzero = [d for d in diffs if d != 0]
    p_w = float(stats.wilcoxon(nonzero).pvalue) if nonzero else 1.0
    p_t = float(stats.ttest_1samp(diffs, 0.0).pvalue) if sd > 0 else math.nan
    return {"mean": mean, "lo": mean - half, "hi": mean + half, "p_w": p_w, "p_t": p_t}


def table(rows: list[dict[str, Any]]) -> str:
    """The markdown table of the rows (see the module docstring)."""
    by = {key(r): r for r in rows}
    head = (
        "| class | limit | seeds | heuristic | mcts | mcts - heuristic [95 % CI] | "
        "Wilcoxon p | t p | W/L/T | ortools (seeds) | ortools / best of ours | "
        "ortools gap % | inside horizon |"
    )
    lines = [head, "| --- " * 13 + "|"]
    limits = sorted({float(r["time_limit"]) for r in rows})
    for limit in limits:
        for name in CLASSES:
            cell = _row(by, name, limit)
            if cell:
                lines.append(cell)
    return "\n".join(lines)


def _row(by: dict[tuple[str, str, float, int], dict[str, Any]], name: str, limit: float) -> str:
    seeds = sorted(
        s
        for (c, m, t, s) in by
        if c == name and m == "heuristic" and t == limit
        if (name, "mcts", limit, s) in by
    )
    if not seeds:
        return ""
    h = [by[(name, "heuristic", limit, s)]["score"] for s in seeds]
    m = [by[(name, "mcts", limit, s)]["score"] for s in seeds]
    diffs = [b - a for a, b in zip(h, m, strict=True)]
    st = paired_stats(diffs)
    tie = [abs(d) <= TIE_REL * max(1.0, abs(a)) for d, a in zip(diffs, h, strict=True)]
    wins = sum(1 for d, t in zip(diffs, tie, strict=True) if d > 0 and not t)
    losses = sum(1 for d, t in zip(diffs, tie, strict=True) if d < 0 and not t)
    o_seeds = [s for s in seeds if (name, "ortools", limit, s) in by]
    if o_seeds:
        o = statistics.fmean(by[(name, "ortools", limit, s)]["score"] for s in o_seeds)
        ours = statistics.fmean(
            max(by[(name, "heuristic", limit, s)]["score"], by[(name, "mcts", limit, s)]["score"])
            for s in o_seeds
        )
        o_cells = f"{o:.2f} ({len(o_seeds)}) | {o / ours:.4f} | {100 * (o - ours) / abs(ours):+.2f}"
    else:
        o_cells = "— | — | —"
    inside = statistics.fmean(
        by[(name, meth, limit, s)]["inside"] for s in seeds for meth in ("heuristic", "mcts")
    )
    return (
        f"| {name} | {limit:g} s | {len(seeds)} | {statistics.fmean(h):.2f} | "
        f"{statistics.fmean(m):.2f} | {st['mean']:+.2f} [{st['lo']:+.2f}, {st['hi']:+.2f}] | "
        f"{st['p_w']:.3g} | {st['p_t']:.3g} | {wins}/{losses}/{len(seeds) - wins - losses} | "
        f"{o_cells} | {100 * inside:.1f} % |"
    )


def ortools_table(rows: list[dict[str, Any]]) -> str:
    """Markdown: OR-Tools' mean against the mean of the better of ours, per class and limit,
    over the seeds OR-Tools ran."""
    by = {key(r): r for r in rows}
    lines = [
        "| instance | limit | seeds | ortools | best of ours | ortools - best of ours | "
        "ortools / best of ours | ortools gap % |",
        "| --- " * 8 + "|",
    ]
    for limit in sorted({float(r["time_limit"]) for r in rows}):
        for name in CLASSES:
            seeds = [
                s
                for (c, m, t, s) in sorted(by)
                if (c, m, t) == (name, "ortools", limit)
                and (name, "heuristic", limit, s) in by
                and (name, "mcts", limit, s) in by
            ]
            if not seeds:
                continue
            o = statistics.fmean(by[(name, "ortools", limit, s)]["score"] for s in seeds)
            ours = statistics.fmean(
                max(by[(name, meth, limit, s)]["score"] for meth in ("heuristic", "mcts"))
                for s in seeds
            )
            lines.append(
                f"| {name} | {limit:g} s | {len(seeds)} | {o:.2f} | {ours:.2f} | {o - ours:+.2f} | "
                f"{o / ours:.4f} | {100 * (o - ours) / abs(ours):+.2f} |"
            )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=Path, default=ROWS, help="JSON lines file of the runs.")
    ap.add_argument("--classes", nargs="+", default=list(CLASSES), choices=list(CLASSES))
    ap.add_argument("--limits", nargs="+", type=float, default=[10.0, 60.0])
    ap.add_argument("--seeds", type=int, default=10, help="Paired seeds 0 .. N-1.")
    ap.add_argument("--ortools-seeds", type=int, default=3, help="OR-Tools seeds run first.")
    ap.add_argument(
        "--ortools-seeds-all", type=int, default=10, help="OR-Tools seeds run after the rest."
    )
    ap.add_argument("--table", action="store_true", help="Only print the table of --rows.")
    args = ap.parse_args()
    if not args.table:
        run(args)
    rows = load_rows(args.rows)
    if rows:
        first = min(r["finished"] for r in rows)
        last = max(r["finished"] for r in rows)
        print(f"\n{len(rows)} runs, {first} - {last}, {rows[-1]['machine']}\n")
    print(table(rows))
    print()
    print(ortools_table(rows))


if __name__ == "__main__":
    main()
