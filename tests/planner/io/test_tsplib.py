"""TSPLIB import and the one-truck route improver against the known optima."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner.io.tsplib import import_tsplib, read_tsplib_coords, tsplib_matrix, tsplib_tour_length
from planner.model.errors import InputError
from planner.routing.tsp import solve_tsp_tour
from planner.solvers import solve
from tests.helpers import TSPLIB


def _optima() -> dict[str, int]:
    path = TSPLIB / "optimal_values.txt"
    out = {}
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) == 2 and not line.startswith("#"):
            out[parts[0]] = int(parts[1])
    return out


def _write(tmp_path: Path, coords: list[tuple[float, float]]) -> Path:
    lines = [
        "NAME : square",
        "TYPE : TSP",
        f"DIMENSION : {len(coords)}",
        "EDGE_WEIGHT_TYPE : EUC_2D",
    ]
    lines += ["NODE_COORD_SECTION", *(f"{i + 1} {x} {y}" for i, (x, y) in enumerate(coords)), "EOF"]
    path = tmp_path / "square.tsp"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_import_is_the_one_truck_special_case(tmp_path: Path) -> None:
    inst = import_tsplib(_write(tmp_path, [(0, 0), (0, 3), (4, 3), (4, 0), (2, 1)]))
    assert [p.id for p in inst.parking_points] == ["1", "2", "3", "4", "5"]
    assert len(inst.trucks) == 1 and inst.trucks[0].start == inst.trucks[0].end == (0.0, 0.0)
    assert inst.customers == () and inst.balance_tolerance is None
    assert (inst.objective.reward, inst.objective.makespan) == (0.0, 1.0)
    result = solve(inst, "heuristic", time_limit=1.0)
    assert result.evaluation.feasible
    assert result.score == pytest.approx(-(10 + 2 * np.hypot(2, 1)), abs=1e-6)


def test_tour_length_uses_the_rounded_metric() -> None:
    coords = np.array([[0, 0], [0, 3], [4, 3], [4, 0.6]])
    assert tsplib_tour_length(coords, [0, 1, 2, 3]) == 3 + 4 + 2 + 4


def test_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"missing\.tsp"):
        import_tsplib(tmp_path / "missing.tsp")
    bad = tmp_path / "bad.tsp"
    bad.write_text("NAME : bad\nTYPE : TSP\nDIMENSION : 2\nEDGE_WEIGHT_TYPE : EXPLICIT\nEOF\n")
    with pytest.raises(InputError, match=r"bad\.tsp"):
        import_tsplib(bad)


def _gap(name: str, seconds: float) -> float:
    """Gap of :mod:`planner.routing.tsp` on TSPLIB's own (rounded-metric) problem."""
    optimum = _optima()[name]
    _, coords = read_tsplib_coords(TSPLIB / f"{name}.tsp")
    tour = solve_tsp_tour(tsplib_matrix(coords), time_limit=seconds, integer=True)
    assert sorted(tour) == list(range(len(coords)))
    return tsplib_tour_length(coords, tour) / optimum - 1.0


def _solver_gap(name: str, seconds: float) -> float:
    """Gap of ``-m heuristic`` on the imported instance (it minimises Euclidean length)."""
    optimum = _optima()[name]
    path = TSPLIB / f"{name}.tsp"
    inst = import_tsplib(path)
    result = solve(inst, "heuristic", time_limit=seconds, seed=0)
    assert result.evaluation.feasible
    _, coords = read_tsplib_coords(path)
    index = inst.parking_index
    tour = [index[p] for p in result.solution.routes[0].stops]
    return tsplib_tour_length(coords, tour) / optimum - 1.0


def test_eil51_within_one_percent_in_ten_seconds() -> None:
    assert _gap("eil51", 9.5) <= 0.01
    assert _solver_gap("eil51", 5.0) <= 0.01


@pytest.mark.slow
@pytest.mark.parametrize("name", ["eil51", "berlin52", "eil76", "kroA100"])
def test_tsplib_within_one_percent(name: str) -> None:
    assert _gap(name, 9.5) <= 0.01
