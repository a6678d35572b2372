"""Route maps of plans, drawn headless."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pytest
from matplotlib.collections import LineCollection

from planner.evaluation.evaluator import Evaluation, evaluate
from planner.instances.generate import generate, preset_config
from planner.model.instance import Instance
from planner.model.solution import Solution, Sortie
from planner.plotting.routes import plot_routes, save_route_plot
from tests.helpers import round_robin_plan


@pytest.fixture(scope="module")
def case() -> tuple[Instance, Solution, Evaluation]:
    instance = generate(preset_config("paper-s"), 1)
    solution = round_robin_plan(instance)
    return instance, solution, evaluate(instance, solution)


def test_route_plot_has_one_line_per_truck(case: tuple[Instance, Solution, Evaluation]) -> None:
    instance, solution, evaluation = case
    ax = plot_routes(instance, solution, evaluation)
    routes = [line for line in ax.lines if line.get_label().startswith("truck ")]
    assert len(routes) == len(instance.trucks) == 2
    # depot -> every stop -> depot
    stops = {r.truck: len(r.stops) for r in solution.routes}
    for line in routes:
        assert len(line.get_xdata()) == stops[line.get_label().split()[1]] + 2
    spokes = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert sum(len(c.get_segments()) for c in spokes) == len(instance.customers)
    assert len(ax.patches) == len(instance.obstacles)
    labels = ax.get_legend_handles_labels()[1]
    for want in ("depot", "parking point", "customer", "building"):
        assert want in labels
    assert "score" in ax.get_title()


def test_spokes_follow_detours(case: tuple[Instance, Solution, Evaluation]) -> None:
    instance, solution, _ = case
    ax = plot_routes(instance, solution)
    segs = [s for c in ax.collections if isinstance(c, LineCollection) for s in c.get_segments()]
    assert any(len(s) > 2 for s in segs)  # at least one sortie bends around a building


def test_stated_path_is_drawn(case: tuple[Instance, Solution, Evaluation]) -> None:
    instance, solution, _ = case
    s0 = solution.sorties[0]
    p = instance.parking_points[instance.parking_index[s0.parking_point]].xy
    c = instance.customers[instance.customer_index[s0.customer]].xy
    path = (p, (p[0] + 0.01, p[1] + 0.01), c, p)
    changed = Solution(
        solution.instance,
        solution.method,
        solution.routes,
        (
            Sortie(s0.truck, s0.drone, s0.parking_point, s0.customer, 99.0, path),
            *solution.sorties[1:],
        ),
    )
    ax = plot_routes(instance, changed, title="custom")
    segs = [
        s for col in ax.collections if isinstance(col, LineCollection) for s in col.get_segments()
    ]
    assert any(len(s) == 4 and tuple(s[1]) == path[1] for s in segs)
    assert ax.get_title() == "custom"


def test_save_route_plot_writes_png(
    tmp_path: Path, case: tuple[Instance, Solution, Evaluation]
) -> None:
    instance, solution, evaluation = case
    out = tmp_path / "sub" / "routes.png"
    save_route_plot(instance, solution, out, evaluation=evaluation)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert [p.name for p in out.parent.iterdir()] == ["routes.png"]  # no temp file left


def test_draws_into_given_axes(case: tuple[Instance, Solution, Evaluation]) -> None:
    from matplotlib.figure import Figure

    instance, solution, evaluation = case
    fig = Figure()
    a, b = fig.subplots(1, 2)
    assert plot_routes(instance, solution, ax=a) is a
    assert plot_routes(instance, solution, evaluation, ax=b) is b
