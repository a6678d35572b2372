"""The exact MIP against brute force on tiny instances, and the bounds."""

from __future__ import annotations

import pytest
from numpy.testing import assert_allclose
from ortools.sat.python import cp_model

from planner.model.instance import Instance, Objective
from planner.planning.plan_data import plan_data
from planner.solvers import solve
from planner.solvers.mip.bound import relaxation_bound
from planner.solvers.mip.candidates import build_candidates
from planner.solvers.mip.model import MipModel
from planner.solvers.mip.solver import score_upper_bound, solve_mip
from planner.solvers.result import Status
from tests.helpers import brute_force, tiny_instance

CASES = {
    "reward": {},
    "makespan": {"objective": Objective(0, 0, 1, 0)},
    "delivery": {"objective": Objective(0, 1, 0, 0)},
    "flight": {"objective": Objective(1, 0, 0, 0.5)},
    "clipped": {"horizon": 18.0, "objective": Objective(1, 0.02, 0, 0), "customers": (2, 3)},
    "mixed-fleet": {
        "trucks": (((0, 0), (6, 6), 1), ((6, 0), (0, 6), 3)),
        "road_factor": 1.3,
        "objective": Objective(1, 0.05, 0.2, 0.1),
        "free_customers": True,
    },
    "no-balance": {"balance": None, "objective": Objective(1, 0.02, 0.05, 0)},
}


def _check(inst: Instance) -> None:
    best, _ = brute_force(inst)
    res = solve_mip(inst, time_limit=20, seed=0)
    assert best is not None
    assert res.status is Status.OPTIMAL
    assert_allclose(res.score, best, rtol=1e-9, atol=1e-9)
    assert_allclose(res.claimed_score, res.score, rtol=1e-9, atol=1e-9)
    assert res.bound is not None and res.bound >= best - 1e-9
    assert relaxation_bound(plan_data(inst)) >= best - 1e-9


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("seed", [0, 1])
def test_mip_matches_brute_force(name: str, seed: int) -> None:
    _check(tiny_instance(seed, **CASES[name]))  # type: ignore[arg-type]


def test_clipping_is_active() -> None:
    inst = tiny_instance(1, **CASES["clipped"])  # type: ignore[arg-type]
    res = solve_mip(inst, time_limit=20, seed=0)
    assert res.evaluation.max_delivery_min > inst.reward_decay_horizon_min


@pytest.mark.parametrize("seed", [2, 7])
def test_binding_balance(seed: int) -> None:
    """A tight tolerance changes the optimum, and the MIP still finds it."""
    kw = {"balance": 0.05, "objective": Objective(1, 0.02, 0.1, 0), "customers": (1, 3)}
    inst = tiny_instance(seed, **kw)  # type: ignore[arg-type]
    free = tiny_instance(seed, **(kw | {"balance": None}))  # type: ignore[arg-type]
    assert brute_force(free)[0] > brute_force(inst)[0] + 1e-6  # type: ignore[operator]
    _check(inst)


def test_balance_needs_a_longer_stop() -> None:
    """Only a non-Pareto (longer) stop schedule meets the balance: Pareto-only misses it."""
    inst = tiny_instance(2, balance=0.05, objective=Objective(1, 0.02, 0.1, 0), customers=(1, 3))
    data = plan_data(inst)
    model = MipModel(data, build_candidates(data, same_duration=False), padding=False)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    assert solver.solve(model.model) == cp_model.INFEASIBLE
    # CP-SAT on Pareto schedules alone (the subset DP and split search off: they use
    # balance-exact schedules whatever this mode says)
    forced = solve_mip(inst, time_limit=10, params={"same_duration": False, "subsets": False})
    assert forced.status not in (Status.OPTIMAL, Status.INFEASIBLE)
    _check(inst)


def test_balance_infeasible() -> None:
    inst = tiny_instance(0, balance=0.05)
    assert brute_force(inst)[0] is None
    res = solve_mip(inst, time_limit=20, seed=0)
    assert res.status is Status.INFEASIBLE
    assert res.bound is None


def test_balance_zero_tolerance_infeasible_is_fast() -> None:
    trucks = (((4.27, 2.4), (4.27, 5.3), 1), ((4.56, 3.83), (3.04, 0.29), 3))
    inst = tiny_instance(
        588,
        trucks=trucks,
        objective=Objective(0.49, 0, 0, 0.22),
        horizon=25.0,
        balance=0.0,
        customers=(1, 3),
        free_customers=True,
    )
    res = solve_mip(inst, time_limit=10, seed=0)
    assert res.status is Status.INFEASIBLE
    assert res.runtime_s < 10


def test_same_seed_same_solution() -> None:
    inst = tiny_instance(3, parking=4, objective=Objective(1, 0.02, 0.05, 0))
    a = solve(inst, "mip", time_limit=10, seed=7)
    b = solve(inst, "mip", time_limit=10, seed=7)
    assert a.solution.routes == b.solution.routes
    assert a.solution.sorties == b.solution.sorties
    assert a.status is Status.OPTIMAL


def test_spec_example(spec_instance: Instance) -> None:
    res = solve_mip(spec_instance, time_limit=20, seed=0)
    assert res.status is Status.OPTIMAL
    assert res.evaluation.feasible
    assert_allclose(res.claimed_score, res.score, rtol=1e-9)


def test_score_upper_bound() -> None:
    inst = tiny_instance(4, parking=3, objective=Objective(1, 0.03, 0.02, 0.01))
    best, _ = brute_force(inst)
    assert best is not None
    assert score_upper_bound(inst, time_limit=0) >= best - 1e-9
    assert_allclose(score_upper_bound(inst, time_limit=5), best, rtol=1e-9)
