"""MCTS: deterministic for a seed, never below its warm start, optimal on tiny instances."""

from __future__ import annotations

import dataclasses
import itertools
import time

import pytest

from planner.instances.generate import generate, preset_config
from planner.model.errors import InputError
from planner.model.instance import Instance
from planner.planning.plan_data import build_solution, plan_data, plan_objective
from planner.routing.schedules import polish_schedules
from planner.solvers import solve
from planner.solvers.heuristic import routes_of
from planner.solvers.result import make_result

BUDGET = {"max_iterations": 25, "warm_iterations": 8}


def _tiny(seed: int, parking: int = 5) -> Instance:
    return generate(dataclasses.replace(preset_config("tiny"), parking_points=parking), seed)


def _enumerate(instance: Instance) -> float:
    """Best balanced score over every truck assignment and order (default schedules)."""
    data = plan_data(instance)
    n, v = data.n_parking, data.n_trucks
    best = -float("inf")
    for owner in itertools.product(range(v), repeat=n):
        groups = [[p for p in range(n) if owner[p] == t] for t in range(v)]
        for routes in itertools.product(*(itertools.permutations(g) for g in groups)):
            score, balanced = plan_objective(data, [list(r) for r in routes])
            if balanced and score > best:
                best = score
    return best


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_mcts_reaches_the_enumerated_optimum_on_tiny_instances(seed: int) -> None:
    inst = _tiny(seed)
    optimum = _enumerate(inst)
    routed = solve(inst, "mcts", time_limit=30, seed=seed, params={**BUDGET, "schedules": False})
    assert routed.evaluation.feasible
    assert routed.score == pytest.approx(optimum, rel=1e-9, abs=1e-9)
    # choosing each stop's schedule for its place in the route can only add to that
    polished = solve(inst, "mcts", time_limit=30, seed=seed, params=BUDGET)
    assert polished.solution.routes == routed.solution.routes
    assert polished.score >= optimum - 1e-9
    assert polished.claimed_score == pytest.approx(polished.score, rel=1e-9, abs=1e-9)


def test_mcts_is_deterministic_for_a_seed_and_exact() -> None:
    inst = generate(dataclasses.replace(preset_config("paper-m"), parking_points=14), 7)
    a = solve(inst, "mcts", time_limit=60, seed=11, params=BUDGET)
    b = solve(inst, "mcts", time_limit=60, seed=11, params=BUDGET)
    assert a.solution.routes == b.solution.routes
    assert a.solution.sorties == b.solution.sorties  # the stop schedules chosen at the end
    assert a.score == b.score
    assert a.iterations == BUDGET["max_iterations"]
    assert a.claimed_score == pytest.approx(a.score, rel=1e-9, abs=1e-9)
    assert a.evaluation.feasible


@pytest.mark.parametrize("seed", [0, 1])
def test_mcts_never_returns_worse_than_its_warm_start(seed: int) -> None:
    inst = generate(
        dataclasses.replace(preset_config("paper-m"), parking_points=18, trucks=3), seed
    )
    result = solve(inst, "mcts", time_limit=60, seed=seed, params=BUDGET)
    assert result.score >= result.info["warm_score"] - 1e-9
    assert result.evaluation.feasible
    scores = [s for _, s in result.history]
    assert scores == sorted(scores)


def test_mcts_returns_its_mip_warm_start_when_that_scores_more(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A MIP plan whose own stop schedules beat every default-schedule plan is kept."""
    inst = generate(preset_config("paper-s"), 3)
    data = plan_data(inst)
    searched = solve(inst, "heuristic", time_limit=5, seed=0, params={"schedules": False})
    routes = routes_of(data, searched.solution)
    score, schedules = polish_schedules(data, routes)
    assert schedules and score > searched.score + 1e-6  # the stand-in MIP plan is better
    stand_in = make_result(
        inst,
        build_solution(data, routes, method="mip", schedules=schedules),
        method="mip",
        seed=0,
        started=time.perf_counter(),
        claimed_score=score,
    )
    monkeypatch.setattr("planner.solvers.mcts.solver.solve_mip", lambda *a, **k: stand_in)
    result = solve(inst, "mcts", time_limit=2.0, seed=0, params={"schedules": False})
    assert result.info["mip_score"] == stand_in.score
    assert result.info["returned"] == "mip warm start"
    assert result.score == pytest.approx(stand_in.score, rel=1e-12)
    assert result.solution.method == "mcts"
    assert result.history[-1][1] == result.score


def test_mcts_is_anytime_under_the_clock() -> None:
    inst = generate(dataclasses.replace(preset_config("paper-m"), parking_points=30, trucks=2), 2)
    result = solve(inst, "mcts", time_limit=2.0, seed=0, params={"patience": 10})
    assert result.runtime_s < 3.0
    assert result.evaluation.feasible
    assert result.iterations > 0


@pytest.mark.parametrize("design", ["perturb", "construct"])
def test_both_designs_are_deterministic_and_never_below_their_warm_start(design: str) -> None:
    inst = generate(dataclasses.replace(preset_config("paper-m"), parking_points=40, trucks=3), 4)
    params = {**BUDGET, "design": design}
    a = solve(inst, "mcts", time_limit=120, seed=3, params=params)
    b = solve(inst, "mcts", time_limit=120, seed=3, params=params)
    assert a.info["design"] == design
    assert a.solution.routes == b.solution.routes and a.score == b.score
    assert a.iterations == BUDGET["max_iterations"]
    assert a.evaluation.feasible
    assert a.info["default_schedule_score"] >= a.info["warm_score"] - 1e-9
    assert a.score >= a.info["default_schedule_score"] - 1e-9


def test_the_perturb_design_counts_one_tree_choice_per_ils_round() -> None:
    inst = generate(dataclasses.replace(preset_config("paper-m"), parking_points=30), 5)
    result = solve(inst, "mcts", time_limit=120, seed=0, params={"max_iterations": 30})
    assert result.info["ils_rounds"] == result.iterations == 30
    assert sum(result.info["perturbations"].values()) == 30
    assert result.info["tree_nodes"] > 1


@pytest.mark.parametrize(
    ("key", "value"), [("design", "random"), ("choice_discount", 1.5), ("choice_exploration", -1)]
)
def test_bad_design_params_are_input_errors(key: str, value: object) -> None:
    with pytest.raises(InputError) as err:
        solve(_tiny(0), "mcts", time_limit=5, seed=0, params={key: value})
    assert err.value.field == f"params.{key}"
