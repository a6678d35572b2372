"""TSPLIB gap table of the one-truck route improver (run by hand).

    .venv/bin/python benchmarks/bench_tsplib.py --seconds 10

For each ``tests/data/tsplib/*.tsp``: (1) the route improver of :mod:`planner.routing.tsp`
on TSPLIB's own problem (the rounded EUC_2D matrix), and (2) ``-m heuristic`` on the
:func:`planner.io.tsplib.import_tsplib` instance, whose objective is the true Euclidean
length; both tours are measured with the rounded metric against the published optimum.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from planner.io.tsplib import import_tsplib, read_tsplib_coords, tsplib_matrix, tsplib_tour_length
from planner.routing.tsp import solve_tsp_tour
from planner.solvers import solve

TSPLIB = Path(__file__).resolve().parents[1] / "tests" / "data" / "tsplib"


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
    print(
        "| instance | optimum | tsp.py (rounded) | gap % | heuristic (Euclidean obj.) "
        "| gap % | seconds each |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for path in sorted(args.folder.glob("*.tsp")):
        _, coords = read_tsplib_coords(path)
        started = time.perf_counter()
        tour = solve_tsp_tour(tsplib_matrix(coords), time_limit=0.97 * args.seconds, integer=True)
        seconds = time.perf_counter() - started
        rounded = tsplib_tour_length(coords, tour)
        inst = import_tsplib(path)
        result = solve(inst, "heuristic", time_limit=args.seconds, seed=0)
        route = [inst.parking_index[p] for p in result.solution.routes[0].stops]
        euclid = tsplib_tour_length(coords, route)
        opt = best.get(path.stem)

        def gap(length: int, opt: int | None = opt) -> str:
            return "—" if opt is None else f"{100 * (length / opt - 1):.2f}"

        print(
            f"| {path.stem} | {opt or '—'} | {rounded} | {gap(rounded)} | {euclid} "
            f"(Euclidean {-result.score:.1f}) | {gap(euclid)} | {seconds:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
