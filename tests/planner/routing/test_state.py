"""Incremental route evaluation agrees with full re-evaluation and the evaluator."""

from __future__ import annotations

import dataclasses
import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.evaluation.evaluator import evaluate
from planner.model.instance import Objective, Truck
from planner.planning.plan_data import build_solution, plan_data, plan_objective
from planner.routing import RouteState, exchange, relocate, two_opt, two_opt_star
from planner.routing.construct import Builder, actions_of
from planner.routing.search import local_search, neighbour_lists, perturb
from planner.routing.state import Changes
from tests.helpers import close, random_routes, routing_instance


def _random_move(rng: random.Random, state: RouteState) -> Changes | None:
    routes = state.stops()
    v = len(routes)
    ru, rv = rng.randrange(v), rng.randrange(v)
    n, m = len(routes[ru]), len(routes[rv])
    kind = rng.randrange(4)
    if n == 0:
        return None
    if kind == 0:
        length = rng.randint(1, min(3, n))
        i = rng.randrange(n - length + 1)
        if ru == rv:
            k = rng.choice([x for x in range(n + 1) if x <= i or x >= i + length])
        else:
            k = rng.randrange(m + 1)
        return relocate(ru, i, length, n, rv, k, m, rng.random() < 0.5)
    if kind == 1:
        i = rng.randrange(n)
        return two_opt(ru, i, rng.randrange(i, n + 1), n)
    if kind == 2:
        if ru == rv:
            return None
        return two_opt_star(ru, rng.randrange(n + 1), n, rv, rng.randrange(m + 1), m)
    if ru == rv:
        if n < 2:
            return None
        i = rng.randrange(n - 1)
        return exchange(ru, i, 1, n, ru, rng.randrange(i + 1, n), 1, n)
    if m == 0:
        return None
    return exchange(ru, rng.randrange(n), 1, n, rv, rng.randrange(m), 1, m)


@pytest.mark.parametrize("kind", ["plain", "mixed"])
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_move_prices_equal_full_evaluation(kind: str, seed: int) -> None:
    inst = routing_instance(kind)
    data = plan_data(inst)
    rng = random.Random(seed)
    state = RouteState(data, random_routes(rng, data.n_parking, data.n_trucks))
    assert close(state.score(), plan_objective(data, state.stops())[0])
    for _ in range(25):
        changes = _random_move(rng, state)
        if changes is None:
            continue
        score, viol = state.price(changes)
        routes = state.stops()
        for v, pieces in changes:
            routes[v] = state.materialise(pieces)
        assert sorted(p for r in routes for p in r) == list(range(data.n_parking))
        ref, balanced = plan_objective(data, routes)
        assert close(score, ref)
        assert balanced == (viol <= 1e-6)
        if rng.random() < 0.4:
            state.apply(changes)
            assert state.stops() == routes
    ev = evaluate(inst, build_solution(data, state.stops(), method="test"))
    assert close(state.score(), ev.score)


def test_local_search_improves_and_stays_exact() -> None:
    inst = routing_instance("mixed")
    data = plan_data(inst)
    rng = np.random.default_rng(0)
    state = RouteState(data, random_routes(random.Random(1), data.n_parking, data.n_trucks))
    before = state.score()
    near = neighbour_lists(data, 8)
    local_search(state, near, rng)
    assert state.violation() <= 1e-7 or state.score() >= before
    perturb(state, near, rng, 3)
    local_search(state, near, rng)
    ev = evaluate(inst, build_solution(data, state.stops(), method="test"))
    assert close(state.score(), ev.score)


def test_builder_replays_a_plan_and_scores_it() -> None:
    inst = routing_instance("mixed")
    data = plan_data(inst)
    routes = random_routes(random.Random(2), data.n_parking, data.n_trucks)
    routes[1] = routes[1] + routes[0]
    routes[0] = []
    builder = Builder(data)
    for action in actions_of(builder, routes):
        builder.step(action)
    assert builder.routes == routes
    score, viol = builder.result()
    ref, balanced = plan_objective(data, routes)
    assert close(score, ref)
    assert balanced == (viol <= 1e-6)


def test_single_truck_objective_without_customers() -> None:
    inst = dataclasses.replace(
        routing_instance("plain"),
        trucks=(Truck("t", (0.0, 0.0), (1.0, 1.0), 1),),
        customers=(),
        objective=Objective(reward=0.0, makespan=1.0),
        balance_tolerance=None,
    )
    data = plan_data(inst)
    state = RouteState(data, [list(range(data.n_parking))])
    assert close(state.score(), plan_objective(data, state.stops())[0])
