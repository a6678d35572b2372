"""Is a time limit a promise? Whole `planner solve` processes timed against `--time-limit`.

    .venv/bin/python benchmarks/bench_time_limits.py --out out/bench-time-limits

For every method on paper-s/m/l and T = 2, 5, 10 s, a fresh process runs
``planner solve INSTANCE -m METHOD --time-limit T -o FILE --quiet`` and its wall-clock
time is measured from the parent: interpreter start-up, imports, policy load, kernel
compile, the solve and writing the file all count. The promise is
``wall <= T + max(1 s, 5 % of T)``. Writes ``time_limits.json`` and a Markdown table
(``time_limits.md``) for docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("greedy", "heuristic", "mcts", "mip", "ortools", "hybrid")
INSTANCES = ("paper-s", "paper-m", "paper-l")
LIMITS = (2.0, 5.0, 10.0)


def allowance(limit: float) -> float:
    """The promised end: T plus max(1 s, 5 %)."""
    return limit + max(1.0, 0.05 * limit)


def run_one(instance: str, method: str, limit: float, out: Path) -> dict[str, object]:
    """One fresh ``planner solve`` process, timed from here."""
    target = out / f"{instance}.{method}.{limit:g}.json"
    cmd = [
        str(Path(sys.executable).with_name("planner")),
        "solve",
        str(ROOT / "instances" / f"{instance}.json"),
        "-m",
        method,
        "--time-limit",
        f"{limit:g}",
        "-o",
        str(target),
        "--json",
    ]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    return {
        "instance": instance,
        "method": method,
        "time_limit": limit,
        "wall_s": round(wall, 3),
        "allowed_s": allowance(limit),
        "within": wall <= allowance(limit),
        "exit": res.returncode,
        "written": target.exists(),
    }


def table(rows: list[dict[str, object]]) -> str:
    """Markdown: one row per method and instance, one column per T (wall s, ✓ within)."""
    head = "| method | instance | " + " | ".join(f"T = {t:g} s" for t in LIMITS) + " |"
    lines = [head, "| --- | --- | " + " | ".join("---" for _ in LIMITS) + " |"]
    for m in METHODS:
        for i in INSTANCES:
            cells = []
            for t in LIMITS:
                r = next(
                    r for r in rows if (r["method"], r["instance"], r["time_limit"]) == (m, i, t)
                )
                mark = "" if r["within"] else " **over**"
                cells.append(f"{r['wall_s']:.2f}{mark}")
            lines.append(f"| {m} | {i} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "bench-time-limits")
    ap.add_argument("--methods", default=",".join(METHODS))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    methods = [m for m in args.methods.split(",") if m]
    started = datetime.now(UTC)
    saved = args.out / "time_limits.json"
    # rows of methods not rerun now are kept from the last run (--methods reruns a few)
    rows = (
        [r for r in json.loads(saved.read_text())["rows"] if r["method"] not in methods]
        if (saved.exists())
        else []
    )
    for m in methods:
        for i in INSTANCES:
            for t in LIMITS:
                row = run_one(i, m, t, args.out)
                rows.append(row)
                print(json.dumps(row), flush=True)
    meta = {
        "machine": f"{platform.machine()} {platform.processor()} ({platform.python_version()})",
        "started_utc": started.isoformat(timespec="minutes"),
        "finished_utc": datetime.now(UTC).isoformat(timespec="minutes"),
    }
    (args.out / "time_limits.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    if {r["method"] for r in rows} >= set(METHODS):
        (args.out / "time_limits.md").write_text(table(rows) + "\n")
    over = [r for r in rows if not r["within"]]
    print(f"{len(rows) - len(over)} of {len(rows)} runs within T + max(1 s, 5 %)")


if __name__ == "__main__":
    main()
