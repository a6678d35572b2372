"""Gantt charts of plans, drawn headless."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pytest
from matplotlib.collections import PolyCollection

from planner.evaluation.evaluator import Evaluation, evaluate
from planner.instances.generate import generate, preset_config
from planner.model.instance import Instance
from planner.model.solution import Solution
from planner.plotting.canvas import save_axes_png
from planner.plotting.timeline import plot_gantt
from tests.helpers import round_robin_plan


@pytest.fixture(scope="module")
def case() -> tuple[Instance, Solution, Evaluation]:
    instance = generate(preset_config("paper-s"), 1)
    solution = round_robin_plan(instance)
    return instance, solution, evaluate(instance, solution)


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


def test_draws_into_given_axes(case: tuple[Instance, Solution, Evaluation]) -> None:
    from matplotlib.figure import Figure

    instance, solution, evaluation = case
    ax = Figure().add_subplot()
    assert plot_gantt(instance, solution, evaluation, ax=ax) is ax
