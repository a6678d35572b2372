"""``-m ortools``: feasible evaluator-scored plans, an exact model where it claims to be,
honest params, determinism under a solution limit, and no better than the brute force."""

from __future__ import annotations

import dataclasses

import pytest

from planner.comparison.runner import DEFAULT_METHODS
from planner.io.json_io import load_instance, solution_to_dict
from planner.model.errors import InputError
from planner.model.instance import Instance, Objective
from planner.planning.plan_data import plan_data, plan_objective
from planner.solvers import params_class, solve
from planner.solvers.budget import clear_stop, request_stop
from planner.solvers.ortools import OrtoolsParams, solve_ortools
from planner.solvers.ortools.model import (
    Linearisation,
    Scales,
    build_model,
    linearise,
    to_index_routes,
)
from tests.helpers import ROOT, brute_force, close, routing_instance, tiny_instance

#: Short and deterministic: every round ends on its solution limit long before the clock.
QUICK = {"solution_limit": 40}


def _check(result) -> None:
    """Feasible and exactly scored, or honestly reported as not found."""
    assert close(result.claimed_score, result.score)
    if result.evaluation.feasible:
        assert result.status.value == "FEASIBLE"
    else:
        assert result.status.value == "NOT_FOUND"
    codes = {v.code for v in result.evaluation.violations}
    assert codes <= {"balance"}, codes


@pytest.mark.parametrize("name", ["paper-s", "paper-m"])
def test_paper_instances_get_feasible_balanced_plans(name: str) -> None:
    inst = load_instance(ROOT / "instances" / f"{name}.json")
    result = solve(inst, "ortools", time_limit=30, params=QUICK)
    _check(result)
    assert result.evaluation.feasible  # balanced: the evaluator checks rule 6.7
    assert result.method == result.solution.method == "ortools"
    greedy = solve(inst, "greedy", time_limit=30)
    assert result.score >= greedy.score - 1e-9  # it starts from, and keeps, the greedy plan
    assert result.iterations > 0
    polished = solve(inst, "ortools", time_limit=30, params={**QUICK, "schedules": True})
    _check(polished)
    assert polished.solution.routes == result.solution.routes
    assert polished.score >= result.score - 1e-9


def test_mixed_fleet_other_strategies_and_rounds() -> None:
    """Mixed drone counts, all four weights, a short horizon (clip crossed), truck ends
    apart from their starts, an OR-Tools first-solution strategy and several rounds."""
    inst = _mixed_fleet("mixed")
    for params in (
        {"first_solution": "PATH_CHEAPEST_ARC", "rounds": 2},
        {"metaheuristic": "TABU_SEARCH", "travel_weight": 0.5, "rounds": 1},
        {"rounds": 4, "tangents": True, "schedules": True},
    ):
        result = solve_ortools(inst, time_limit=30, params={**QUICK, **params})
        _check(result)
        assert result.score >= solve(inst, "greedy").score - 1e-9


def _mixed_fleet(kind: str) -> Instance:
    """:func:`routing_instance` with 1, 2, 3 drones, every weight on, and truck ends apart
    from their starts; ``mixed`` has a 90-minute horizon (many deliveries clipped)."""
    inst = routing_instance(kind)
    ends = [(9.0, 0.5), (0.5, 9.0), (5.0, 5.0)]
    trucks = tuple(
        dataclasses.replace(t, drones=d, end=e)
        for t, d, e in zip(inst.trucks, (1, 2, 3), ends, strict=True)
    )
    weights = Objective(reward=1.0, delivery_time=0.03, makespan=0.7, flight_time=0.1)
    return dataclasses.replace(inst, trucks=trucks, objective=weights)


def _model_estimate(inst: Instance, routes: list[list[int]], lines: Linearisation) -> float:
    """Everything delivered at time 0, less the lines' constant and OR-Tools' cost of
    ``routes``; checks on the way that the end cumuls are the route times."""
    data = plan_data(inst)
    model = build_model(
        data, Scales(1000.0, 1e7), lines, travel_weight=0.0, window=None, balance_weight=10.0
    )
    routing = model.routing
    routing.CloseModel()
    assignment = routing.RestoreAssignment(
        routing.ReadAssignmentFromRoutes(to_index_routes(model, routes), True)
    )
    for v, route in enumerate(routes):
        end = assignment.Value(model.time.CumulVar(routing.End(v))) / 1000.0
        assert abs(end - data.route_time(v, route)) < 1e-3 * (len(route) + 1)
    w = inst.objective
    reward = sum(float(s.reward.sum()) for s in data.stops)
    flight = sum(float(s.flight_min.sum()) for s in data.stops)
    cost = assignment.ObjectiveValue() / 1e7
    return w.reward * reward - w.flight_time * flight - lines.constant - cost


@pytest.mark.parametrize("kind", ["plain", "mixed"])
def test_model_is_exact_at_the_plan_it_is_linearised_at(kind: str) -> None:
    """Cumuls are the timeline and the cost is the score lost, clip included, at the plan
    the lines touch (up to rounding); the steep lines alone overcharge clipped plans."""
    inst = _mixed_fleet(kind)
    data = plan_data(inst)
    greedy = solve(inst, "greedy").solution
    routes = [[inst.parking_index[p] for p in r.stops] for r in greedy.routes]
    score, _ = plan_objective(data, routes)
    at_plan = _model_estimate(inst, routes, linearise(data, routes))
    assert abs(at_plan - score) < 1e-3 * max(1.0, abs(score))
    steep = _model_estimate(inst, routes, linearise(data))
    if kind == "plain":  # no delivery reaches the horizon: the same lines
        assert max(data.route_time(v, r) for v, r in enumerate(routes)) < 480.0
        assert abs(steep - at_plan) < 1e-6 * max(1.0, abs(score))
    else:
        assert linearise(data, routes).constant > 0
        assert steep < score - 1e-3  # late customers charged their steep lines


def test_unknown_or_bad_params_are_input_errors() -> None:
    inst = load_instance(ROOT / "instances" / "tiny.json")
    bad = (
        {"bogus": 1},
        {"metaheuristic": "NOPE"},
        {"first_solution": "NOPE"},
        {"rounds": 0},
        {"solution_limit": 0},
        {"cost_scale": 0.0},
        {"time_scale": "x"},
    )
    for params in bad:
        with pytest.raises(InputError) as err:
            solve(inst, "ortools", time_limit=5, params=params)
        assert err.value.field.startswith("params.") and err.value.id == "ortools"
    assert params_class("ortools") is OrtoolsParams
    assert "ortools" in DEFAULT_METHODS


def test_deterministic_for_fixed_params_and_seed() -> None:
    inst = load_instance(ROOT / "instances" / "paper-m.json")
    runs = [solve_ortools(inst, time_limit=60, seed=3, params=QUICK) for _ in range(2)]
    assert solution_to_dict(runs[0].solution) == solution_to_dict(runs[1].solution)
    assert runs[0].score == runs[1].score


@pytest.mark.parametrize("seed", [0, 1, 2, 5])
def test_tiny_instances_against_brute_force(seed: int) -> None:
    inst = tiny_instance(seed, parking=3, balance=0.3 if seed % 2 else 0.05)
    best, _ = brute_force(inst)
    result = solve_ortools(inst, time_limit=30, params=QUICK)
    _check(result)
    if best is None:
        assert not result.evaluation.feasible
    elif result.evaluation.feasible:
        assert result.score <= best + 1e-9


def test_a_stop_request_returns_the_start_plan_at_once() -> None:
    inst = load_instance(ROOT / "instances" / "paper-m.json")
    request_stop()
    try:
        result = solve_ortools(inst, time_limit=60)
    finally:
        clear_stop()
    _check(result)
    assert result.info["plan"] == "greedy" and result.iterations == 0
