"""Schedule choice on fixed routes: exact against the evaluator, never worse, balanced."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.evaluation.evaluator import evaluate
from planner.io.json_io import load_instance
from planner.planning.plan_data import build_solution, plan_data, plan_objective
from planner.planning.scheduling import schedule_times
from planner.routing.schedules import polish_schedules
from planner.routing.search import local_search, neighbour_lists
from planner.routing.state import RouteState
from planner.solvers.budget import Budget
from tests.helpers import close, random_routes, routing_instance

PAPER_M = Path(__file__).parents[3] / "instances" / "paper-m.json"
PAPER_L = PAPER_M.with_name("paper-l.json")


@pytest.mark.parametrize("kind", ["plain", "mixed"])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_polished_score_is_the_evaluators_and_never_worse(kind: str, seed: int) -> None:
    inst = routing_instance(kind)
    data = plan_data(inst)
    routes = random_routes(random.Random(seed), data.n_parking, data.n_trucks)
    default, balanced = plan_objective(data, routes)
    score, chosen = polish_schedules(data, routes)
    ev = evaluate(inst, build_solution(data, routes, method="test", schedules=chosen))
    assert close(score, ev.score)
    assert score >= default - 1e-9
    if balanced:
        assert ev.feasible
    for (v, p), queues in chosen.items():
        assert sorted(k for q in queues for k in q) == list(range(len(data.stops[p].customers)))
        assert queues in [c.queues for c in data.pareto_schedules(v, p)]


def test_polishing_improves_a_searched_plan_on_paper_m() -> None:
    inst = load_instance(PAPER_M)
    data = plan_data(inst)
    state = RouteState(data, random_routes(random.Random(0), data.n_parking, data.n_trucks))
    local_search(state, neighbour_lists(data, 12), np.random.default_rng(0))
    routes = state.stops()
    score, chosen = polish_schedules(data, routes)
    assert chosen  # the default LPT/Smith schedule is not the best everywhere
    assert score > state.score() + 1e-6
    assert evaluate(inst, build_solution(data, routes, method="t", schedules=chosen)).feasible


def test_polishing_past_the_deadline_keeps_the_defaults() -> None:
    inst = load_instance(PAPER_M)
    data = plan_data(inst)
    routes = random_routes(random.Random(3), data.n_parking, data.n_trucks)
    score, chosen = polish_schedules(data, routes, budget=Budget(0.0))
    assert chosen == {}
    assert close(score, plan_objective(data, routes)[0])


def test_polishing_paper_l_uses_shorter_large_stop_splits_and_is_exact() -> None:
    """paper-l's stops are too large to enumerate: the shortest splits found are chosen."""
    inst = load_instance(PAPER_L)
    data = plan_data(inst)
    routes = random_routes(random.Random(1), data.n_parking, data.n_trucks)
    default, _ = plan_objective(data, routes)
    score, chosen = polish_schedules(data, routes)
    ev = evaluate(inst, build_solution(data, routes, method="t", schedules=chosen))
    assert close(score, ev.score)
    assert score > default + 1.0
    shorter = [
        (v, p)
        for (v, p), queues in chosen.items()
        if schedule_times(data.stops[p].flight_min, inst.drone.handling_min, queues)[0]
        < data.default_schedule(v, p)[1] - 1e-6
    ]
    assert len(shorter) >= 5
