"""The MIP's exact split search (balance binding, two trucks) against brute force."""

from __future__ import annotations

import dataclasses

import pytest
from numpy.testing import assert_allclose

from planner.instances.generate import generate, preset_config
from planner.model.instance import Instance, Objective
from planner.planning.plan_data import plan_data
from planner.solvers.mip.candidates import build_candidates, plan_score
from planner.solvers.mip.solver import solve_mip
from planner.solvers.mip.splits import _Side, is_linear, search_splits
from planner.solvers.mip.subsets import subset_bound
from planner.solvers.result import Status
from tests.helpers import brute_force, tiny_instance

TIGHT = {"objective": Objective(1, 0.02, 0.1, 0), "customers": (1, 3)}
FLEETS: dict[str, dict[str, object]] = {
    "default": {},
    "identical": {"trucks": (((0.0, 0.0), (0.0, 0.0), 2),) * 2},
    "mixed": {"trucks": (((0, 0), (6, 6), 1), ((6, 0), (0, 6), 3)), "road_factor": 1.3},
}


def _setup(inst: Instance):  # type: ignore[no-untyped-def]
    data = plan_data(inst)
    sub = subset_bound(data, build_candidates(data, same_duration=False))
    assert sub is not None
    return data, build_candidates(data, same_duration=True), sub


@pytest.mark.parametrize("fleet", sorted(FLEETS))
@pytest.mark.parametrize("seed", range(6))
def test_search_finds_the_brute_force_optimum(fleet: str, seed: int) -> None:
    """From no incumbent, just below and at the optimum: the search's answer is right."""
    inst = tiny_instance(seed, balance=0.05, **(TIGHT | FLEETS[fleet]))  # type: ignore[arg-type]
    best, _ = brute_force(inst)
    data, cands, sub = _setup(inst)
    assert is_linear(data, cands)
    finished, plan = search_splits(data, cands, sub, None)
    assert finished
    if best is None:
        assert plan is None
        return
    assert plan is not None
    score, ok = plan_score(data, cands, plan)
    assert ok
    assert_allclose(score, best, rtol=1e-9, atol=1e-9)
    finished, plan = search_splits(data, cands, sub, best - 1e-3)
    assert finished and plan is not None
    assert_allclose(plan_score(data, cands, plan)[0], best, rtol=1e-9, atol=1e-9)
    assert search_splits(data, cands, sub, best) == (True, None)


@pytest.mark.parametrize("seed", range(4))
def test_side_bounds_are_the_split_optimum_without_balance(seed: int) -> None:
    """The backward completion DP is exact without balance (linear case, no makespan)."""
    inst = tiny_instance(seed, balance=None, parking=4, objective=Objective(1, 0.05, 0, 0))
    data, cands, sub = _setup(inst)
    for mask, bound in sub.partition_bounds.items():
        sides = [
            _Side(data, cands, v, [p for p in range(4) if (mask >> p & 1) == (v == 0)])
            for v in (0, 1)
        ]
        assert_allclose(sides[0].top() + sides[1].top(), bound, rtol=1e-12, atol=1e-12)


def test_solver_proves_infeasible_balance_by_search() -> None:
    inst = tiny_instance(0, balance=0.05)
    assert brute_force(inst)[0] is None
    res = solve_mip(inst, time_limit=20, seed=0)
    assert res.status is Status.INFEASIBLE
    assert res.info["splits"]["proved"]


def test_clipped_instances_are_left_to_cp_sat() -> None:
    inst = tiny_instance(1, horizon=18.0, balance=0.05, objective=Objective(1, 0.02, 0, 0))
    data = plan_data(inst)
    assert not is_linear(data, build_candidates(data, same_duration=True))
    best, _ = brute_force(inst)
    res = solve_mip(inst, time_limit=20, seed=0)
    assert "splits" not in res.info or not res.info["splits"]["proved"]
    if best is not None:
        assert res.status is Status.OPTIMAL
        assert_allclose(res.score, best, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(("points", "tol"), [(8, 0.05), (10, 0.1)])
def test_generated_tight_balance_agrees_with_cp_sat(points: int, tol: float) -> None:
    """Generated instances whose balance binds (the DP's best plan is unbalanced): the
    split search proves them, and CP-SAT alone (no DP) finds nothing better."""
    config = dataclasses.replace(preset_config("paper-s"), parking_points=points)
    inst = dataclasses.replace(generate(config, 0), balance_tolerance=tol)
    res = solve_mip(inst, time_limit=60, seed=0)
    assert not res.info["subsets"]["proved"]
    assert res.status is Status.OPTIMAL and res.info["splits"]["proved"]
    cp_only = solve_mip(inst, time_limit=5, seed=0, params={"subsets": False})
    assert cp_only.score <= res.score + 1e-9 * abs(res.score)
