"""CP-SAT in a child process: answers as in-process, killed past its deadline, stops on request."""

from __future__ import annotations

import multiprocessing as mp
import threading

import numpy as np
import pytest
from ortools.sat.python import cp_model

from planner.solvers.budget import clear_stop, request_stop
from planner.solvers.mip import child
from planner.solvers.mip.child import CpOutcome, solve_in_child


def _knapsack(
    n: int, k: int, seed: int = 0
) -> tuple[cp_model.CpModel, list[cp_model.IntVar], np.ndarray]:
    """A multi-dimensional 0/1 knapsack: feasible at once, its optimum slow to prove when big."""
    rng = np.random.default_rng(seed)
    model = cp_model.CpModel()
    x = [model.new_bool_var(f"x{i}") for i in range(n)]
    w = rng.integers(10, 100, (k, n))
    for j in range(k):
        model.add(sum(int(w[j, i]) * x[i] for i in range(n)) <= int(w[j].sum() // 3))
    v = rng.integers(10, 100, n)
    model.maximize(sum(int(v[i]) * x[i] for i in range(n)))
    return model, x, v


def _params(limit: float) -> cp_model.CpSolver:
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = limit
    solver.parameters.num_workers = 1
    solver.parameters.random_seed = 0
    return solver


def _objective(outcome: CpOutcome, x: list[cp_model.IntVar], v: np.ndarray) -> int:
    return sum(int(v[i]) * outcome.value(x[i]) for i in range(len(x)))


@pytest.mark.parametrize("fork", [True, False])
def test_small_model_answers_as_in_process(fork: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """In a forked child, or in this process where fork is not used, CP-SAT's answer."""
    monkeypatch.setattr(child, "FORK", fork)
    model, x, v = _knapsack(12, 2)
    solver = _params(10.0)
    status = solver.solve(model)
    outcome = solve_in_child(model, solver.parameters)
    assert status == cp_model.OPTIMAL
    assert outcome.status == cp_model.OPTIMAL and outcome.status_name == "OPTIMAL"
    assert not outcome.killed
    assert outcome.objective_value == solver.objective_value
    assert _objective(outcome, x, v) == round(solver.objective_value)
    assert [outcome.value(xi) for xi in x] == [solver.value(xi) for xi in x]
    assert outcome.value(~x[0]) == 1 - solver.value(x[0])


def test_infeasible_model() -> None:
    model = cp_model.CpModel()
    a = model.new_int_var(0, 3, "a")
    model.add(a > 5)
    outcome = solve_in_child(model, _params(5.0).parameters)
    assert outcome.status == cp_model.INFEASIBLE and outcome.solution == ()
    assert not outcome.killed


def test_overrun_is_killed_and_keeps_the_streamed_solution() -> None:
    """CP-SAT told to run 60 s, the parent's limit 0.5 s: killed near 0.5 + grace."""
    model, x, v = _knapsack(300, 10)
    streamed: list[tuple[float, float, int]] = []
    outcome = solve_in_child(
        model, _params(60.0).parameters, lambda o, b, c: streamed.append((o, b, c)),
        limit_s=0.5, grace_s=0.3,
    )  # fmt: skip
    assert outcome.killed
    assert outcome.wall_s < 5.0  # 0.8 s plus process start and kill, far below 60
    assert outcome.status == cp_model.FEASIBLE
    assert streamed and streamed[-1][0] == outcome.objective_value
    assert [c for _, _, c in streamed] == list(range(1, len(streamed) + 1))
    # the kept solution is a real one: its objective is the streamed objective
    assert _objective(outcome, x, v) == round(outcome.objective_value)
    assert outcome.best_objective_bound >= outcome.objective_value


def test_stop_request_stops_the_child() -> None:
    model, _, _ = _knapsack(300, 10)
    timer = threading.Timer(0.5, request_stop)
    timer.start()
    try:
        outcome = solve_in_child(model, _params(60.0).parameters)
    finally:
        timer.cancel()
        clear_stop()
    assert outcome.wall_s < 5.0
    assert not outcome.killed  # CP-SAT answered the stop within the grace
    assert outcome.status in (cp_model.FEASIBLE, cp_model.OPTIMAL)


def test_limit_defaults_to_cp_sat_time_limit() -> None:
    model, _, _ = _knapsack(300, 10)
    outcome = solve_in_child(model, _params(0.3).parameters)
    assert not outcome.killed  # CP-SAT stopped itself at its limit, before the grace ran out
    assert outcome.status == cp_model.FEASIBLE


def _objective_in_worker() -> tuple[bool, float]:
    model, _, _ = _knapsack(12, 2)
    outcome = solve_in_child(model, _params(10.0).parameters)
    return outcome.killed, outcome.objective_value


@pytest.mark.skipif(not child.FORK, reason="forked children on Linux only")
def test_runs_inside_a_daemonic_pool_worker() -> None:
    """``planner compare`` solves in pool workers, which multiprocessing forbids children."""
    model, _, _ = _knapsack(12, 2)
    solver = _params(10.0)
    solver.solve(model)
    with mp.get_context("fork").Pool(1) as pool:
        killed, objective = pool.apply(_objective_in_worker)
    assert not killed and objective == solver.objective_value
