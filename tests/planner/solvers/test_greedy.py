"""Greedy baseline: invariants on random instances, determinism, claimed = evaluated."""

from __future__ import annotations

import random
from collections import Counter
from dataclasses import replace

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from planner.evaluation.evaluator import evaluate
from planner.instances.generate import generate, preset_config
from planner.io.json_io import solution_to_dict
from planner.model.solution import Solution
from planner.planning.plan_data import plan_data
from planner.solvers import solve
from planner.solvers.greedy import repair_balance

configs = st.builds(
    lambda trucks, drones, pps, lo, extra, obstacles, tol: replace(
        preset_config("paper-s"),
        trucks=trucks,
        drones_per_truck=drones,
        parking_points=pps,
        customers_per_stop=(lo, lo + extra),
        obstacles=obstacles,
        balance_tolerance=tol,
    ),
    st.integers(1, 3),
    st.integers(1, 3),
    st.integers(1, 9),
    st.integers(0, 3),
    st.integers(0, 3),
    st.integers(0, 3),
    st.sampled_from([None, 0.3, 0.05]),
)

SLOW = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SLOW
@given(configs, st.integers(0, 10_000))
def test_greedy_serves_everyone_once_and_visits_every_stop_once(config, seed):
    inst = generate(config, seed)
    result = solve(inst, "greedy", seed=seed)
    sol = result.solution
    assert Counter(s.customer for s in sol.sorties) == Counter(c.id for c in inst.customers)
    stops = [p for r in sol.routes for p in r.stops]
    assert sorted(stops) == sorted(p.id for p in inst.parking_points)
    assert sorted(r.truck for r in sol.routes) == sorted(t.id for t in inst.trucks)
    codes = {v.code for v in result.evaluation.violations}
    assert codes <= {"balance"}, codes
    assert_allclose(result.claimed_score, result.score, rtol=1e-9, atol=1e-9)


@SLOW
@given(configs, st.integers(0, 10_000), st.randoms(use_true_random=False))
def test_permuting_sorties_across_drones_keeps_metrics(config, seed, rnd: random.Random):
    inst = generate(config, seed)
    sol = solve(inst, "greedy", seed=seed).solution
    # Interleave different drones' sorties randomly while keeping each drone's own order.
    queues: dict[tuple[str, str, int], list[int]] = {}
    for i, s in enumerate(sol.sorties):
        queues.setdefault((s.truck, s.parking_point, s.drone), []).append(i)
    pending = [list(q) for q in queues.values()]
    order: list[int] = []
    while pending:
        q = rnd.choice(pending)
        order.append(q.pop(0))
        if not q:
            pending.remove(q)
    shuffled = replace(sol, sorties=tuple(sol.sorties[i] for i in order))
    assert evaluate(inst, shuffled).to_dict() == evaluate(inst, sol).to_dict()


@SLOW
@given(configs, st.integers(0, 10_000))
def test_evaluation_never_fails_on_arbitrary_plans(config, seed):
    inst = generate(config, seed)
    rnd = random.Random(seed)
    sol = solve(inst, "greedy", seed=seed).solution
    sorties = list(sol.sorties)
    rnd.shuffle(sorties)
    broken = replace(
        sol, sorties=tuple(sorties[: rnd.randint(0, len(sorties))]), routes=sol.routes[:-1]
    )
    ev = evaluate(inst, broken)
    assert ev.served <= len(inst.customers)
    assert (not ev.feasible) or (len(inst.trucks) == 1 and not inst.trucks)


def test_same_seed_gives_byte_identical_solution():
    inst = generate(preset_config("paper-m"), 3)
    a = solution_to_dict(solve(inst, "greedy", seed=7).solution)
    b = solution_to_dict(solve(inst, "greedy", seed=7).solution)
    assert a == b


def test_repair_reaches_balance_when_possible():
    inst = generate(replace(preset_config("paper-m"), balance_tolerance=0.05), 2)
    data = plan_data(inst)
    lopsided = [list(range(data.n_parking)), []]
    repaired = repair_balance(data, lopsided)
    times = [data.route_time(v, r) for v, r in enumerate(repaired)]
    assert max(times) <= 1.05 * min(times) + 1e-6
    assert sorted(p for r in repaired for p in r) == list(range(data.n_parking))


def test_greedy_on_bundled_paper_instances_is_feasible():
    from planner.io.json_io import load_instance
    from tests.helpers import ROOT

    for name in ("paper-s", "paper-m", "paper-l"):
        inst = load_instance(ROOT / "instances" / f"{name}.json")
        result = solve(inst, "greedy")
        assert result.evaluation.feasible, name
        assert isinstance(result.solution, Solution)
