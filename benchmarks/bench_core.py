"""Core speed: loading, evaluating and greedy solving at scale (run by hand).

    .venv/bin/python benchmarks/bench_core.py

Targets (issue 2): evaluate 500 parking points / 5,000 customers / 20 obstacles < 1 s,
load + validate it < 2 s; greedy on paper-l < 1 s and on the 5,000-customer instance < 30 s.
"""

from __future__ import annotations

import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from planner.evaluation.evaluator import evaluate
from planner.instances.generate import generate, preset_config
from planner.io.json_io import load_instance, save_instance
from planner.solvers import solve

ROOT = Path(__file__).resolve().parents[1]


def timed(fn, repeat: int = 3):  # type: ignore[no-untyped-def]
    best = float("inf")
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    config = replace(
        preset_config("paper-l"),
        name="scale-500",
        parking_points=500,
        customers_per_stop=(10, 10),
        obstacles=20,
    )
    t_gen, big = timed(lambda: generate(config, 1), repeat=1)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.json"
        save_instance(big, path)
        t_load, loaded = timed(lambda: load_instance(path))
        t_greedy_big, res_big = timed(lambda: solve(loaded, "greedy", time_limit=30), repeat=1)
        # Each evaluation gets a freshly loaded instance, so no cached planning data helps.
        t_eval = float("inf")
        for _ in range(3):
            fresh = load_instance(path)
            t0 = time.perf_counter()
            ev = evaluate(fresh, res_big.solution)
            t_eval = min(t_eval, time.perf_counter() - t0)
    paper_l = load_instance(ROOT / "instances" / "paper-l.json")
    t_greedy_l, res_l = timed(lambda: solve(paper_l, "greedy"))
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}")
    print(f"generate 500 pp / {len(big.customers)} customers / 20 obstacles: {t_gen:.2f} s")
    print(f"load + validate: {t_load:.2f} s")
    print(f"evaluate (freshly loaded instance): {t_eval:.3f} s, feasible={ev.feasible}")
    print(
        f"greedy on the 5,000-customer instance: {t_greedy_big:.2f} s, "
        f"feasible={res_big.evaluation.feasible}"
    )
    print(f"greedy on paper-l: {t_greedy_l:.3f} s, score={res_l.score:.2f}")


if __name__ == "__main__":
    main()
