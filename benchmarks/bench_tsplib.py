"""TSPLIB gap table of the one-truck route improver (run by hand).

    .venv/bin/python benchmarks/bench_tsplib.py --seconds 10

Imports each ``../shared/benchmarks/tsplib/*.tsp`` with :func:`planner.tsplib.import_tsplib`,
solves it with ``-m heuristic`` (which hands the one-truck case to OR-Tools' guided local
search) and prints the tour length under TSPLIB's rounded metric against the optimum.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from planner.solvers import solve
from planner.tsplib import import_tsplib, read_tsplib_coords, tsplib_tour_length

TSPLIB = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "tsplib"


def optima(folder: Path) -> dict[str, int]:
    out = {}
    for line in (folder / "optimal_values.txt").read_text().splitlines():
        parts = line.split()
        if len(parts) == 2 and not line.startswith("#"):
            out[parts[0]] = int(parts[1])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--folder", type=Path, default=TSPLIB)
    ap.add_argument("--seconds", type=float, default=10.0)
    args = ap.parse_args()
    best = optima(args.folder)
    print(f"date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print("| instance | optimum | length | gap % | seconds |")
    print("| --- | --- | --- | --- | --- |")
    for path in sorted(args.folder.glob("*.tsp")):
        inst = import_tsplib(path)
        started = time.perf_counter()
        result = solve(inst, "heuristic", time_limit=args.seconds, seed=0)
        seconds = time.perf_counter() - started
        _, coords = read_tsplib_coords(path)
        tour = [inst.parking_index[p] for p in result.solution.routes[0].stops]
        length = tsplib_tour_length(coords, tour)
        opt = best.get(path.stem)
        gap = "—" if opt is None else f"{100 * (length / opt - 1):.2f}"
        print(f"| {path.stem} | {opt or '—'} | {length} | {gap} | {seconds:.1f} |", flush=True)


if __name__ == "__main__":
    main()
