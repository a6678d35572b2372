"""The heuristic solver: feasible, exact claimed scores, deterministic, never below greedy."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planner.instances.generate import generate, preset_config
from planner.model.instance import Instance
from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import plan_data
from planner.routing import RouteState
from planner.routing.search import local_search, neighbour_lists, perturb
from planner.solvers import solve
from planner.solvers.greedy import solve_greedy
from planner.solvers.heuristic import iterated_local_search, routes_of


def _instance(seed: int = 0, parking: int = 12, trucks: int = 2) -> Instance:
    config = dataclasses.replace(preset_config("paper-m"), parking_points=parking, trucks=trucks)
    return generate(config, seed)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_local_search_keeps_a_feasible_start_feasible(seed: int) -> None:
    inst = _instance(seed, parking=16, trucks=3)
    data = plan_data(inst)
    greedy = solve_greedy(inst, time_limit=1.0)
    assert greedy.evaluation.feasible
    state = RouteState(data, routes_of(data, greedy.solution))
    near = neighbour_lists(data, 8)
    rng = np.random.default_rng(seed)
    local_search(state, near, rng)
    assert state.violation() <= SEARCH_BALANCE_EPS_MIN
    assert state.score() >= greedy.evaluation.score - 1e-9
    score, balanced, best = iterated_local_search(
        data, state.stops(), rng, max_iterations=30, neighbours=near
    )
    assert balanced
    assert RouteState(data, best).violation() <= SEARCH_BALANCE_EPS_MIN
    assert score >= state.score() - 1e-9
    perturb(state, near, rng, 3)  # may break balance; the search repairs it first
    local_search(state, near, rng)
    assert state.violation() <= SEARCH_BALANCE_EPS_MIN


def test_heuristic_is_exact_deterministic_and_beats_greedy() -> None:
    inst = _instance(3)
    params = {"max_iterations": 40}
    a = solve(inst, "heuristic", time_limit=60, seed=5, params=params)
    b = solve(inst, "heuristic", time_limit=60, seed=5, params=params)
    assert a.evaluation.feasible
    assert a.claimed_score == pytest.approx(a.score, rel=1e-9, abs=1e-9)
    assert a.solution.routes == b.solution.routes
    assert a.solution.sorties == b.solution.sorties  # the stop schedules chosen at the end
    assert a.score >= solve_greedy(inst, time_limit=1.0).score - 1e-9
    assert a.iterations == 40
    scores = [s for _, s in a.history]
    assert scores == sorted(scores)


def test_heuristic_respects_the_time_limit() -> None:
    inst = _instance(4, parking=40, trucks=3)
    result = solve(inst, "heuristic", time_limit=1.5, seed=0)
    assert result.evaluation.feasible
    assert result.runtime_s < 2.5
    assert result.claimed_score == pytest.approx(result.score, rel=1e-9, abs=1e-9)
