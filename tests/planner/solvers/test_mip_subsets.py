"""The MIP's exact subset DP and its CP-SAT cuts, against brute force on tiny instances."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from planner.instances.generate import generate, preset_config
from planner.model.instance import Instance, Objective
from planner.planning.plan_data import plan_data
from planner.solvers import solve
from planner.solvers.budget import Budget
from planner.solvers.mip.candidates import build_candidates, plan_score
from planner.solvers.mip.solver import solve_mip
from planner.solvers.mip.subsets import SubsetBound, route_frontiers, slack, subset_bound
from planner.solvers.result import Status
from tests.helpers import brute_force, random_fleet, tiny_instance

SAME_DEPOT = (0.0, 0.0)
CASES: dict[str, dict[str, object]] = {
    "reward": {},
    "makespan": {"objective": Objective(1, 0.02, 0.3, 0)},
    "clipped": {"horizon": 18.0, "objective": Objective(1, 0.02, 0, 0), "customers": (2, 3)},
    "flight": {"objective": Objective(1, 0.05, 0.1, 0.5)},
    "one-truck": {"trucks": ((SAME_DEPOT, SAME_DEPOT, 2),), "parking": 4},
    "identical": {"trucks": ((SAME_DEPOT, SAME_DEPOT, 2),) * 2, "parking": 4},
    # differ only in drones, only in the end depot, and in everything
    "drones-differ": {"trucks": ((SAME_DEPOT, SAME_DEPOT, 1), (SAME_DEPOT, SAME_DEPOT, 3))},
    "end-differs": {"trucks": ((SAME_DEPOT, SAME_DEPOT, 2), (SAME_DEPOT, (5.0, 5.0), 2))},
    "mixed": {
        "trucks": (((0, 0), (6, 6), 1), ((6, 0), (0, 6), 3)),
        "road_factor": 1.3,
        "objective": Objective(1, 0.05, 0.2, 0.1),
        "free_customers": True,
    },
}


def _dp(inst: Instance) -> SubsetBound:
    data = plan_data(inst)
    sub = subset_bound(data, build_candidates(data, same_duration=False))
    assert sub is not None
    return sub


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dp_is_the_optimum_without_balance(name: str, seed: int) -> None:
    """Without the balance the DP is exact: its bound is the brute-force optimum."""
    inst = tiny_instance(seed, **(CASES[name] | {"balance": None}))  # type: ignore[arg-type]
    best, _ = brute_force(inst)
    sub = _dp(inst)
    assert best is not None and sub.plan is not None and sub.plan_score is not None
    assert_allclose(sub.bound, best, rtol=1e-12, atol=1e-12)
    assert_allclose(float(sub.plan_score), best, rtol=1e-12, atol=1e-12)
    res = solve_mip(inst, time_limit=20, seed=0)
    assert res.status is Status.OPTIMAL and res.info["subsets"]["proved"]
    assert_allclose(res.score, best, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("balance", [0.0, 0.05, 0.3])
def test_dp_bounds_and_plans_with_balance(name: str, balance: float) -> None:
    """With the balance: the bound is >= the optimum, its plan feasible, its proof right."""
    inst = tiny_instance(3, **(CASES[name] | {"balance": balance}))  # type: ignore[arg-type]
    best, _ = brute_force(inst)
    data = plan_data(inst)
    cands = build_candidates(data, same_duration=False)
    sub = subset_bound(data, cands)
    assert sub is not None
    if best is not None:
        assert sub.bound >= best - 1e-12
    if sub.plan is not None:
        assert sub.plan_score is not None
        score, ok = plan_score(data, cands, sub.plan)
        assert ok and best is not None and score <= best + 1e-12
        assert_allclose(score, sub.plan_score, rtol=1e-12)
    for mask, bound in sub.partition_bounds.items():
        assert bound <= sub.bound
        assert mask < 1 << data.n_parking


def test_partition_bounds_are_exact_per_split() -> None:
    """Each split's bound is the best plan with that split (brute force, balance off)."""
    inst = tiny_instance(4, **(CASES["mixed"] | {"balance": None}))  # type: ignore[arg-type]
    data = plan_data(inst)
    sub = _dp(inst)
    for mask, bound in sub.partition_bounds.items():
        # the split as an instance: each truck may visit only its own parking points
        keep = [[p for p in range(data.n_parking) if (mask >> p & 1) == (v == 0)] for v in (0, 1)]
        assert_allclose(bound, _split_brute_force(inst, keep), rtol=1e-12, atol=1e-12)
    assert len(sub.partition_bounds) == 1 << data.n_parking


def _split_brute_force(inst: Instance, keep: list[list[int]]) -> float:
    """Brute force over plans where truck ``v`` serves exactly ``keep[v]``."""
    import itertools

    from planner.evaluation.evaluator import evaluate
    from planner.planning.plan_data import build_solution
    from tests.helpers import all_schedules

    data = plan_data(inst)
    best = -np.inf
    for routes in itertools.product(*(itertools.permutations(k) for k in keep)):
        keys = [(v, p) for v, r in enumerate(routes) for p in r]
        options = [
            all_schedules(len(data.stops[p].customers), int(data.drones[v])) for v, p in keys
        ]
        for pick in itertools.product(*options):
            schedules = dict(zip(keys, pick, strict=True))
            sol = build_solution(data, routes, method="b", schedules=schedules)
            best = max(best, evaluate(inst, sol).score)
    return float(best)


@pytest.mark.parametrize("splits", [True, False])
def test_balance_binds(splits: bool) -> None:
    """The DP cannot prove these alone. The split search proves the brute-force optimum;
    without it, CP-SAT under the DP's cap does, with the DP's bound among its bounds."""
    for seed in (0, 2, 4, 7):
        kw = {"balance": 0.05, "objective": Objective(1, 0.02, 0.1, 0), "customers": (1, 3)}
        inst = tiny_instance(seed, **kw)  # type: ignore[arg-type]
        best, _ = brute_force(inst)
        res = solve_mip(inst, time_limit=20, seed=0, params={"splits": splits})
        if best is None:
            assert res.status is Status.INFEASIBLE
            continue
        assert not res.info["subsets"]["proved"]
        if splits:
            assert res.info["splits"]["proved"]
        assert res.status is Status.OPTIMAL
        assert_allclose(res.score, best, rtol=1e-9, atol=1e-9)
        assert res.bound is not None and res.bound >= best - 1e-9
        assert ("splits" in res.info) == splits
        assert res.info["subset_bound"] >= best


@pytest.mark.parametrize("subsets", [True, False])
def test_random_tiny_instances_match_brute_force(subsets: bool) -> None:
    """Seeded-random instances (fleets, depots, weights, horizons, tolerances): every
    OPTIMAL claim, with and without the DP, is the brute-force optimum."""
    rng = np.random.default_rng(2026)
    for _ in range(12):
        trucks, weights = random_fleet(rng)
        inst = tiny_instance(
            int(rng.integers(1000)),
            parking=int(rng.integers(2, 5)),
            trucks=trucks,
            objective=Objective(*(float(x) for x in weights)) if weights.any() else None,
            horizon=float(rng.choice([15, 40, 480])),
            balance=[None, 0.0, 0.05, 0.3][int(rng.integers(4))],
            free_customers=bool(rng.integers(2)),
        )
        best, _ = brute_force(inst)
        res = solve_mip(inst, time_limit=20, seed=0, params={"subsets": subsets})
        if best is None:
            assert res.status is Status.INFEASIBLE
            continue
        assert res.status is Status.OPTIMAL
        assert abs(res.score - best) <= 1e-6 * max(1.0, abs(best))
        assert res.bound is not None and res.bound >= best - 1e-9


def test_twin_trucks_share_frontiers_but_others_do_not() -> None:
    kw = CASES["drones-differ"] | {"customers": (2, 3)}
    inst = tiny_instance(1, **kw)  # type: ignore[arg-type]
    data = plan_data(inst)
    cands = build_candidates(data, same_duration=False)
    f0, f1 = (route_frontiers(data, cands, v) for v in (0, 1))
    assert f0 is not None and f1 is not None
    full = (1 << data.n_parking) - 1
    # the three-drone truck serves every stop no slower than the one-drone truck
    assert max(c[1] for c in f1[0][full]) >= max(c[1] for c in f0[0][full])
    assert f0[0][full] != f1[0][full]
    sub = subset_bound(data, cands)
    assert sub is not None and sub.labels == f0[1] + f1[1]
    twins = tiny_instance(1, **(CASES["identical"] | {"customers": (2, 3)}))  # type: ignore[arg-type]
    twin_data = plan_data(twins)
    twin_cands = build_candidates(twin_data, same_duration=False)
    one = route_frontiers(twin_data, twin_cands, 0)
    twin_sub = subset_bound(twin_data, twin_cands)
    assert one is not None and twin_sub is not None and twin_sub.labels == one[1]


def test_dp_respects_its_budget_and_scope() -> None:
    big = generate(dataclasses.replace(preset_config("paper-s"), parking_points=10), 0)
    big_data = plan_data(big)
    assert subset_bound(big_data, build_candidates(big_data), Budget(0.0)) is None
    three = tiny_instance(0, trucks=((SAME_DEPOT, SAME_DEPOT, 1),) * 3)
    three_data = plan_data(three)
    assert subset_bound(three_data, build_candidates(three_data)) is None


def test_ten_parking_points_proved() -> None:
    """A benchmark instance CP-SAT alone cannot prove in 60 s: proved, and no other
    method (the local search, CP-SAT alone for a few seconds) finds a better plan."""
    inst = generate(dataclasses.replace(preset_config("paper-s"), parking_points=10), 0)
    res = solve_mip(inst, time_limit=60, seed=0)
    assert res.status is Status.OPTIMAL and res.info["subsets"]["proved"]
    assert res.bound is not None and abs(res.bound - res.score) <= slack(res.score)
    heuristic = solve(inst, "heuristic", time_limit=2, seed=0)
    cp_only = solve_mip(inst, time_limit=3, seed=0, params={"subsets": False})
    assert heuristic.score <= res.score + slack(res.score)
    assert cp_only.score <= res.score + slack(res.score)
    assert cp_only.status is not Status.OPTIMAL


def test_clipped_binding_balance_is_proved() -> None:
    """Found by the stress run: clipped rewards and a binding balance, so neither the DP
    nor the split search proves it; CP-SAT under the DP's cap must (split no-goods had
    left it at UNKNOWN after 20 s)."""
    trucks = (
        ((4.063704828407288, 5.9097698736618804), (3.692260640761808, 0.25439969537405216), 3),
        ((2.6094440418436298, 3.524034789808203), (3.8284960131862844, 0.16021559892424997), 3),
    )
    inst = tiny_instance(
        370,
        customers=(1, 3),
        trucks=trucks,
        objective=Objective(0.88, 0.64, 0.51, 0),
        horizon=15.0,
        balance=0.2,
        free_customers=True,
    )
    best, _ = brute_force(inst)
    res = solve_mip(inst, time_limit=20, seed=0)
    assert best is not None and not res.info["subsets"]["proved"]
    assert res.status is Status.OPTIMAL
    assert_allclose(res.score, best, rtol=1e-9, atol=1e-9)
