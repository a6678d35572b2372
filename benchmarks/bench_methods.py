"""Score against time for greedy, heuristic, mip and mcts (run by hand, not in CI).

    .venv/bin/python benchmarks/bench_methods.py --out docs/img

Instances: ``instances/paper-m.json``, ``instances/paper-l.json`` and two generated ones
(paper-l setting with 60 and 150 parking points, 3 trucks, seed 1). For heuristic and mcts
each seed runs once per time in ``--runs`` (default 10 and 60 s); the other time points
(1, 5, 30 s) are read from the best-so-far curve of the longest run. mip runs once per
instance at 10 s where it has at most ``--mip-max`` parking points. Writes
``bench_methods.json``, a markdown table (stdout) and ``bench_methods.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import time
from pathlib import Path
from typing import Any

from planner.instances.generate import generate, preset_config
from planner.io.json_io import load_instance
from planner.model.instance import Instance
from planner.planning.plan_data import plan_data
from planner.solvers import solve

ROOT = Path(__file__).resolve().parents[1]
POINTS = (1.0, 5.0, 10.0, 30.0, 60.0)
COLORS = {"greedy": "tab:gray", "mip": "tab:purple", "heuristic": "tab:orange", "mcts": "tab:green"}


def instances(names: list[str]) -> dict[str, Instance]:
    """The benchmark instances by name (``gen-60``/``gen-150``: generated, 3 trucks)."""
    out = {}
    for name in names:
        if name.startswith("gen-"):
            pp = int(name.split("-")[1])
            cfg = dataclasses.replace(
                preset_config("paper-l"), parking_points=pp, trucks=3, name=name
            )
            out[name] = generate(cfg, 1)
        else:
            out[name] = load_instance(ROOT / "instances" / f"{name}.json")
    return out


def at(history: list[list[float]], t: float) -> float:
    """Best score found by time ``t`` (NaN before the first)."""
    best = math.nan
    for sec, score in history:
        if sec <= t + 1e-9:
            best = score if math.isnan(best) else max(best, score)
    return best


def run(args: argparse.Namespace) -> dict[str, Any]:
    results: dict[str, Any] = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "runs": [],
    }
    for name, inst in instances(args.instances).items():
        seeds = args.seeds if name not in args.one_seed else args.seeds[:1]
        g = solve(inst, "greedy", time_limit=10, seed=0)
        results["runs"].append(
            {
                "instance": name,
                "method": "greedy",
                "seed": 0,
                "limit": 0.0,
                "score": g.score,
                "history": [[g.runtime_s, g.score]],
            }
        )
        if plan_data(inst).n_parking <= args.mip_max:
            m = solve(inst, "mip", time_limit=10, seed=0)
            results["runs"].append(
                {
                    "instance": name,
                    "method": "mip",
                    "seed": 0,
                    "limit": 10.0,
                    "score": m.score,
                    "runtime": m.runtime_s,
                    "history": [[m.runtime_s, m.score]],
                }
            )
            print(name, "mip", round(m.score, 2), round(m.runtime_s, 1), flush=True)
        for method in ("heuristic", "mcts"):
            for seed in seeds:
                for limit in args.runs:
                    r = solve(inst, method, time_limit=limit, seed=seed)
                    assert r.evaluation.feasible, (name, method, seed)
                    hist = [[float(s), float(v)] for s, v in r.history] + [[r.runtime_s, r.score]]
                    results["runs"].append(
                        {
                            "instance": name,
                            "method": method,
                            "seed": seed,
                            "limit": limit,
                            "score": r.score,
                            "iterations": r.iterations,
                            "history": hist,
                        }
                    )
                    print(name, method, seed, limit, round(r.score, 2), r.iterations, flush=True)
    return results


def table(results: dict[str, Any]) -> list[dict[str, Any]]:
    """Mean score per (instance, method, time point) over seeds.

    For ``heuristic`` and ``mcts`` two rows: the final, evaluator-scored results of the
    runs made with that time limit (10 s and 60 s), and ``<method> curve``, the best-so-far
    of the longest run at every time point, which records the search's plans with default
    stop schedules (the final schedule choice comes after it).
    """
    rows = []
    runs = results["runs"]
    names = list(dict.fromkeys(r["instance"] for r in runs))
    for name in names:
        for method in ("greedy", "mip", "heuristic", "mcts"):
            mine = [r for r in runs if r["instance"] == name and r["method"] == method]
            if not mine:
                continue
            seeds = sorted({r["seed"] for r in mine})
            kinds = ["final", "curve"] if method in ("heuristic", "mcts") else ["final"]
            for kind in kinds:
                row: dict[str, Any] = {
                    "instance": name,
                    "method": method if kind == "final" else f"{method} curve",
                    "seeds": len(seeds),
                }
                for t in POINTS:
                    vals = [_value(method, kind, [r for r in mine if r["seed"] == s], t)
                            for s in seeds]  # fmt: skip
                    row[f"{t:g}s"] = (
                        statistics.fmean(vals)
                        if vals and not any(math.isnan(v) for v in vals)
                        else math.nan
                    )
                rows.append(row)
    return rows


def _value(method: str, kind: str, runs_s: list[dict[str, Any]], t: float) -> float:
    """One seed's score at time point ``t`` (NaN where that kind has none)."""
    if method in ("greedy", "mip"):
        return float(runs_s[0]["score"]) if runs_s[0]["limit"] <= t else math.nan
    if kind == "final":
        exact = [r for r in runs_s if r["limit"] == t]
        return float(exact[0]["score"]) if exact else math.nan
    longest = max(runs_s, key=lambda r: r["limit"])
    # the last history point is the final (schedule-chosen) result: leave it out
    return at(longest["history"][:-1], t) if longest["limit"] >= t else math.nan


def markdown(rows: list[dict[str, Any]]) -> str:
    head = "| instance | method | seeds | " + " | ".join(f"{t:g} s" for t in POINTS) + " |"
    lines = [head, "|" + " --- |" * (3 + len(POINTS))]
    for r in rows:
        cells = ["—" if math.isnan(r[f"{t:g}s"]) else f"{r[f'{t:g}s']:.2f}" for t in POINTS]
        lines.append(
            f"| {r['instance']} | {r['method']} | {r['seeds']} | " + " | ".join(cells) + " |"
        )
    return "\n".join(lines)


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(r["instance"] for r in rows))
    fig = Figure(figsize=(4 * len(names), 3.4))
    for k, name in enumerate(names):
        ax = fig.add_subplot(1, len(names), k + 1)
        for r in rows:
            if r["instance"] != name:
                continue
            ys = [r[f"{t:g}s"] for t in POINTS]
            method = r["method"].removesuffix(" curve")
            if r["method"].endswith(" curve"):
                ax.plot(POINTS, ys, "-", label=r["method"], color=COLORS[method], lw=1)
                continue
            style = "--" if method in ("greedy", "mip") else "o"
            ax.plot(POINTS, ys, style, label=r["method"], markersize=5, color=COLORS[method])
        ax.set_xscale("log")
        ax.set_title(name)
        ax.set_xlabel("time limit (s)")
        if k == 0:
            ax.set_ylabel("score (mean over seeds)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", nargs="+", default=["paper-m", "paper-l", "gen-60", "gen-150"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument(
        "--one-seed", nargs="*", default=["paper-m"], help="instances run with the first seed only"
    )
    ap.add_argument("--runs", nargs="+", type=float, default=[10.0, 60.0])
    ap.add_argument("--mip-max", type=int, default=30)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    ap.add_argument("--replot", action="store_true", help="only redraw from the saved json")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    js = args.out / "bench_methods.json"
    results = json.loads(js.read_text()) if args.replot else run(args)
    js.write_text(json.dumps(results, indent=1))
    rows = table(results)
    print(f"date: {results['date']}")
    print(markdown(rows))
    plot(rows, args.out / "bench_methods.png")


if __name__ == "__main__":
    main()
