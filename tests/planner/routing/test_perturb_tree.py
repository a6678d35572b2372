"""The perturbation tree: valid choices, valid perturbations, the ILS loop it guides."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.instances.generate import generate, preset_config
from planner.planning.plan_data import PlanData, plan_data, plan_objective
from planner.routing.perturb_tree import (
    KINDS,
    PARTS,
    Choice,
    PerturbTree,
    WalkClock,
    WalkStats,
    perturb_choice,
    tree_guided_ils,
)
from planner.routing.search import local_search, neighbour_lists
from planner.routing.state import RouteState
from planner.solvers.greedy import solve_greedy
from planner.solvers.heuristic import ACCEPT_FRACTION, routes_of


def _data(parking: int = 24, trucks: int = 3, seed: int = 1) -> PlanData:
    config = dataclasses.replace(preset_config("paper-s"), parking_points=parking, trucks=trucks)
    return plan_data(generate(config, seed))


DATA = _data()
NEAR = neighbour_lists(DATA, 12)


def _greedy_routes(data: PlanData) -> list[list[int]]:
    return routes_of(data, solve_greedy(data.instance, time_limit=5, seed=0).solution)


ROUTES = _greedy_routes(DATA)


def _links(route: list[int]) -> dict[int, tuple[int, int]]:
    """Each stop's (predecessor, successor), -1 for the depot."""
    ext = [-1, *route, -1]
    return {p: (ext[i], ext[i + 2]) for i, p in enumerate(route)}


NO_CLOCK = WalkClock(None, lambda: 0.0, lambda: 0.0)


def test_choose_tries_every_option_of_a_level_before_repeating_one() -> None:
    tree = PerturbTree(3, 24, exploration=0.3, discount=1.0)
    rng = np.random.default_rng(0)
    kinds = []
    for _ in range(len(KINDS)):
        choice, path = tree.choose(rng)
        kinds.append(choice.kind)
        tree.backup(path, 0.0)
    assert sorted(kinds) == sorted(KINDS)
    for _ in range(50):
        choice, path = tree.choose(rng)
        assert choice.kind in KINDS
        assert 1 <= choice.strength <= 1 + min(4, 24 // 8)
        assert 0 <= choice.truck < 3
        assert 0 <= choice.part < PARTS
        assert len(path) == 5  # the root and one node per level
        tree.backup(path, 1.0)
    assert tree.root.visits == 53


def test_backup_normalises_gains_and_ignores_losses() -> None:
    tree = PerturbTree(2, 16, exploration=0.3, discount=1.0)
    rng = np.random.default_rng(1)
    _, path = tree.choose(rng)
    assert tree.backup(path, -5.0) == 0.0
    assert tree.backup(path, 4.0) == 1.0
    assert tree.backup(path, 1.0) == pytest.approx(0.25)
    assert path[-1].mean() == pytest.approx(1.25 / 3)


def test_a_rewarded_kind_is_chosen_more_often() -> None:
    tree = PerturbTree(2, 40, exploration=0.3, discount=1.0)
    rng = np.random.default_rng(2)
    counts = dict.fromkeys(KINDS, 0)
    for _ in range(300):
        choice, path = tree.choose(rng)
        counts[choice.kind] += 1
        tree.backup(path, 1.0 if choice.kind == "far" else 0.0)
    assert counts["far"] > 0.6 * 300


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(KINDS),
    strength=st.integers(1, 5),
    truck=st.integers(0, 2),
    part=st.integers(0, PARTS - 1),
    seed=st.integers(0, 2**16),
)
def test_perturb_choice_keeps_every_stop_once_and_reports_the_changed_links(
    kind: str, strength: int, truck: int, part: int, seed: int
) -> None:
    state = RouteState(DATA, ROUTES)
    before = state.stops()
    touched = perturb_choice(
        state, NEAR, np.random.default_rng(seed), Choice(kind, strength, truck, part)
    )
    after = state.stops()
    assert sorted(p for r in after for p in r) == list(range(DATA.n_parking))
    assert (before != after) == bool(touched)
    for v, route in enumerate(after):
        old = _links(before[v])
        assert {p for p, nb in _links(route).items() if old.get(p) != nb} <= touched
    score, _ = plan_objective(DATA, after)
    assert state.score() == pytest.approx(score, rel=1e-9, abs=1e-9)


def test_perturb_choice_from_an_empty_route_draws_any_stop() -> None:
    routes = [ROUTES[0] + ROUTES[1] + ROUTES[2], [], []]
    state = RouteState(DATA, routes)
    touched = perturb_choice(state, NEAR, np.random.default_rng(3), Choice("near", 3, 2, 1))
    assert sorted(p for r in state.stops() for p in r) == list(range(DATA.n_parking))
    assert touched


def _walk(seed: int, rounds: int) -> tuple[float, bool, list[list[int]], WalkStats]:
    tree = PerturbTree(DATA.n_trucks, DATA.n_parking, exploration=0.3, discount=0.99)
    stats = WalkStats()
    score, ok, best = tree_guided_ils(
        DATA,
        ROUTES,
        np.random.default_rng(seed),
        tree,
        NEAR,
        clock=NO_CLOCK,
        accept_fraction=ACCEPT_FRACTION,
        max_iterations=rounds,
        stats=stats,
    )
    return score, ok, best, stats


def test_tree_guided_ils_is_deterministic_for_a_seed_and_exact() -> None:
    a = _walk(5, 60)
    b = _walk(5, 60)
    assert a[:3] == b[:3]
    assert a[3].rounds == 60
    assert sum(a[3].kinds.values()) == 60
    score, balanced = plan_objective(DATA, a[2])
    assert balanced and a[1]
    assert a[0] == pytest.approx(score, rel=1e-9, abs=1e-9)
    assert sorted(p for r in a[2] for p in r) == list(range(DATA.n_parking))


def test_tree_guided_ils_is_never_worse_than_its_first_descent() -> None:
    state = RouteState(DATA, ROUTES)
    local_search(state, NEAR, np.random.default_rng(7))
    score, ok, _, stats = _walk(7, 40)
    assert ok
    assert score >= state.score() - 1e-9  # the same first descent (same seed), then only gains
    curve = [s for _, s in stats.history]
    assert curve == sorted(curve) and math.isclose(curve[-1], score)
