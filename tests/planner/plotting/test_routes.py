"""Plots of plans: route maps, Gantt charts and histograms, drawn headless."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pytest
from matplotlib.collections import LineCollection, PolyCollection

from planner.evaluation.evaluator import Evaluation, evaluate
from planner.instances.generate import generate, preset_config
from planner.model.instance import Instance
from planner.model.solution import Route, Solution, Sortie
from planner.plotting.routes import (
    plot_delivery_histogram,
    plot_gantt,
    plot_routes,
    save_axes_png,
    save_route_plot,
)


def _round_robin(instance: Instance, method: str = "round-robin") -> Solution:
    """Parking points dealt to trucks in turn; each stop's customers dealt to its drones."""
    stops: dict[str, list[str]] = {t.id: [] for t in instance.trucks}
    owner: dict[str, str] = {}
    for i, p in enumerate(instance.parking_points):
        truck = instance.trucks[i % len(instance.trucks)].id
        stops[truck].append(p.id)
        owner[p.id] = truck
    sorties = []
    count: dict[str, int] = {}
    for c in instance.customers:
        assert c.parking_point is not None
        truck = owner[c.parking_point]
        drones = instance.trucks[instance.truck_index[truck]].drones
        k = count.get(c.parking_point, 0)
        count[c.parking_point] = k + 1
        sorties.append(Sortie(truck, k % drones, c.parking_point, c.id))
    routes = tuple(Route(t, tuple(s)) for t, s in stops.items())
    return Solution(instance.name, method, routes, tuple(sorties))


@pytest.fixture(scope="module")
def case() -> tuple[Instance, Solution, Evaluation]:
    instance = generate(preset_config("paper-s"), 1)
    solution = _round_robin(instance)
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


def test_gantt_rows(tmp_path: Path, case: tuple[Instance, Solution, Evaluation]) -> None:
    instance, solution, evaluation = case
    ax = plot_gantt(instance, solution, evaluation)
    rows = len(instance.trucks) + sum(t.drones for t in instance.trucks)
    assert len(ax.get_yticks()) == rows
    bars = [c for c in ax.collections if isinstance(c, PolyCollection)]
    n_bars = sum(len(c.get_paths()) for c in bars)
    stops, legs = len(evaluation.stops), len(evaluation.stops) + len(instance.trucks)
    assert n_bars == stops + legs + len(solution.sorties)
    save_axes_png(ax, tmp_path / "gantt.png")
    assert (tmp_path / "gantt.png").stat().st_size > 1000


def test_delivery_histogram(case: tuple[Instance, Solution, Evaluation]) -> None:
    instance, _, evaluation = case
    other = evaluate(instance, _round_robin(instance, "again"))
    ax = plot_delivery_histogram({"round-robin": evaluation, "again": other})
    labels = ax.get_legend_handles_labels()[1]
    assert len(labels) == 2 and labels[0].startswith("round-robin (mean")
    assert len(ax.patches) == 2


def test_draws_into_given_axes(case: tuple[Instance, Solution, Evaluation]) -> None:
    from matplotlib.figure import Figure

    instance, solution, evaluation = case
    fig = Figure()
    a, b, c = fig.subplots(1, 3)
    assert plot_routes(instance, solution, ax=a) is a
    assert plot_gantt(instance, solution, evaluation, ax=b) is b
    assert plot_delivery_histogram({"x": evaluation}, ax=c) is c
