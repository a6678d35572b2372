"""Time budgets on a fake clock (no sleeping), and solvers under an expired budget."""

from __future__ import annotations

import dataclasses
import math
import random

import numpy as np
import pytest

from planner.evaluation.evaluator import evaluate
from planner.instances.generate import generate, preset_config
from planner.planning.plan_data import plan_data
from planner.routing.search import local_search, neighbour_lists
from planner.routing.state import RouteState
from planner.solvers.budget import Budget
from planner.solvers.heuristic import IlsStats, iterated_local_search, solve_heuristic
from planner.solvers.mcts import solve_mcts
from tests.helpers import random_routes


class FakeClock:
    """A clock that moves only when told to."""

    def __init__(self, now: float = 100.0) -> None:
        self.now = now

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += seconds


def test_left_done_and_elapsed_follow_the_clock() -> None:
    clock = FakeClock()
    budget = Budget(10.0, clock)
    assert budget.start == 100.0 and budget.deadline == 110.0
    assert (budget.elapsed(), budget.left(), budget.done()) == (0.0, 10.0, False)
    clock.advance(4.0)
    assert (budget.elapsed(), budget.left(), budget.done()) == (4.0, 6.0, False)
    clock.advance(6.0)
    assert budget.done() and budget.left() == 0.0
    clock.advance(5.0)
    assert budget.left() == 0.0  # never negative
    assert budget.elapsed() == 15.0


def test_an_unlimited_budget_never_runs_out() -> None:
    clock = FakeClock()
    budget = Budget(math.inf, clock)
    clock.advance(1e9)
    assert not budget.done() and budget.left() == math.inf


def test_first_keeps_the_start() -> None:
    clock = FakeClock()
    budget = Budget(10.0, clock)
    clock.advance(3.0)
    search = budget.first(0.5)
    assert search.start == budget.start and search.seconds == 5.0
    assert search.elapsed() == budget.elapsed() == 3.0
    clock.advance(2.0)
    assert search.done() and not budget.done()
    with pytest.raises(ValueError, match="fraction"):
        budget.first(-0.1)
    with pytest.raises(ValueError, match="fraction"):
        budget.first(1.5)
    with pytest.raises(ValueError, match="fraction"):
        budget.first(math.nan)


def test_sub_is_capped_at_what_is_left() -> None:
    clock = FakeClock()
    budget = Budget(10.0, clock)
    clock.advance(7.0)
    assert budget.sub(2.0).seconds == 2.0
    assert budget.sub(5.0).seconds == pytest.approx(3.0)
    assert budget.sub(-1.0).seconds == 0.0
    assert budget.sub(1.0).start == clock.now


def test_until_ends_at_the_deadline() -> None:
    clock = FakeClock(50.0)
    budget = Budget.until(58.0, clock)
    assert budget.seconds == 8.0 and budget.deadline == 58.0
    assert Budget.until(40.0, clock).seconds == 0.0  # a deadline in the past: spent
    assert Budget.until(40.0, clock).done()


@pytest.mark.parametrize("seconds", [-1.0, math.nan, -math.inf])
def test_rejects_negative_or_nan_seconds(seconds: float) -> None:
    with pytest.raises(ValueError, match="seconds >= 0"):
        Budget(seconds)


def test_zero_seconds_is_spent_at_once() -> None:
    assert Budget(0.0, FakeClock()).done()


def test_local_search_stops_on_a_spent_budget() -> None:
    inst = generate(preset_config("paper-m"), 0)
    data = plan_data(inst)
    routes = random_routes(random.Random(0), data.n_parking, data.n_trucks)
    state = RouteState(data, routes)
    near = neighbour_lists(data, 8)
    rng = np.random.default_rng(0)
    assert local_search(state, near, rng, budget=Budget(0.0)) == 0
    assert state.stops() == routes
    assert local_search(state, near, rng) > 0  # the same search without a limit moves


def test_ils_history_is_timed_by_the_budget() -> None:
    inst = generate(dataclasses.replace(preset_config("paper-m"), parking_points=10), 1)
    data = plan_data(inst)
    clock = FakeClock()
    budget = Budget(60.0, clock)
    clock.advance(7.0)  # e.g. the greedy start took 7 s of the solve's budget
    start = random_routes(random.Random(1), data.n_parking, data.n_trucks)
    stats = IlsStats()
    rng = np.random.default_rng(0)
    iterated_local_search(data, start, rng, budget=budget, max_iterations=3, stats=stats)
    assert stats.rounds == 3
    assert stats.history and all(t == 7.0 for t, _ in stats.history)


def test_heuristic_under_a_spent_budget_returns_a_feasible_plan() -> None:
    inst = generate(dataclasses.replace(preset_config("paper-m"), parking_points=30), 2)
    result = solve_heuristic(inst, time_limit=1e-9, seed=0)
    assert result.evaluation.feasible
    assert result.iterations == 0  # no ILS round started
    assert result.claimed_score == pytest.approx(result.score, rel=1e-9, abs=1e-9)
    assert evaluate(inst, result.solution).feasible


def test_mcts_under_a_spent_budget_returns_its_warm_start() -> None:
    inst = generate(dataclasses.replace(preset_config("paper-m"), parking_points=30), 2)
    result = solve_mcts(inst, time_limit=1e-9, seed=0)
    assert result.evaluation.feasible
    assert result.iterations == 0  # no tree iteration started
    assert result.score >= result.info["warm_score"] - 1e-9
