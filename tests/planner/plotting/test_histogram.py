"""Delivery-time histograms, drawn headless."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pytest

from planner.evaluation.evaluator import Evaluation, evaluate
from planner.instances.generate import generate, preset_config
from planner.model.instance import Instance
from planner.model.solution import Solution
from planner.plotting.histogram import plot_delivery_histogram
from tests.helpers import round_robin_plan


@pytest.fixture(scope="module")
def case() -> tuple[Instance, Solution, Evaluation]:
    instance = generate(preset_config("paper-s"), 1)
    solution = round_robin_plan(instance)
    return instance, solution, evaluate(instance, solution)


def test_delivery_histogram(case: tuple[Instance, Solution, Evaluation]) -> None:
    instance, _, evaluation = case
    other = evaluate(instance, round_robin_plan(instance, "again"))
    ax = plot_delivery_histogram({"round-robin": evaluation, "again": other})
    labels = ax.get_legend_handles_labels()[1]
    assert len(labels) == 2 and labels[0].startswith("round-robin (mean")
    assert len(ax.patches) == 2


def test_draws_into_given_axes(case: tuple[Instance, Solution, Evaluation]) -> None:
    from matplotlib.figure import Figure

    _, _, evaluation = case
    ax = Figure().add_subplot()
    assert plot_delivery_histogram({"x": evaluation}, ax=ax) is ax
