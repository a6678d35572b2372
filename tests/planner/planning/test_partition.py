"""Large-stop splits: shortest makespan against brute force, trade-offs, determinism."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.planning.partition import (
    TRADEOFF_LAMBDAS,
    canonical,
    improve_makespan,
    kk_partition,
    lpt_partition,
    makespan_lower_bound,
    min_makespan_partition,
    tradeoff_partitions,
)

busy_lists = st.lists(st.floats(0.5, 12.0), min_size=1, max_size=8)


def _makespan(busy: Sequence[float], part: Sequence[Sequence[int]]) -> float:
    return max((sum(busy[j] for j in b) for b in part), default=0.0)


def _brute_makespan(busy: Sequence[float], machines: int) -> float:
    best = np.inf
    for labels in itertools.product(range(machines), repeat=len(busy)):
        loads = [0.0] * machines
        for j, m in enumerate(labels):
            loads[m] += busy[j]
        best = min(best, max(loads))
    return float(best)


def _smith_cost(busy: Sequence[float], w: Sequence[float], part: Sequence[Sequence[int]]) -> float:
    """Sum of ``w_k C_k`` with every queue in weighted-shortest-first order."""
    total = clock = 0.0
    for block in part:
        clock = 0.0
        for j in sorted(block, key=lambda j: -w[j] / busy[j]):
            clock += busy[j]
            total += w[j] * clock
    return total


def _assert_partition(part: Sequence[Sequence[int]], n: int, machines: int) -> None:
    assert sorted(j for b in part for j in b) == list(range(n))
    assert len([b for b in part if b]) <= machines


@settings(max_examples=80, deadline=None)
@given(busy_lists, st.integers(1, 4))
def test_min_makespan_matches_brute_force(busy: list[float], machines: int) -> None:
    part = min_makespan_partition(busy, machines)
    _assert_partition(part, len(busy), machines)
    assert abs(_makespan(busy, part) - _brute_makespan(busy, machines)) <= 1e-9
    assert _makespan(busy, part) >= makespan_lower_bound(busy, machines) - 1e-9


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.5, 12.0), min_size=1, max_size=30), st.integers(1, 8))
def test_every_start_is_a_partition_and_descent_never_lengthens(
    busy: list[float], machines: int
) -> None:
    n = len(busy)
    for start in (lpt_partition(busy, machines), kk_partition(busy, machines)):
        _assert_partition(start, n, machines)
        better = improve_makespan(busy, start)
        _assert_partition(better, n, machines)
        assert _makespan(busy, better) <= _makespan(busy, start) + 1e-9
    short = min_makespan_partition(busy, machines, node_limit=200)
    _assert_partition(short, n, machines)
    assert _makespan(busy, short) <= _makespan(busy, lpt_partition(busy, machines)) + 1e-9
    assert short == canonical(short)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(0.5, 12.0), min_size=2, max_size=20),
    st.lists(st.floats(0.0, 3.0), min_size=20, max_size=20),
    st.integers(2, 6),
)
def test_tradeoffs_are_partitions_from_short_to_early(
    busy: list[float], w: list[float], machines: int
) -> None:
    """Each descent lowers (or keeps) its own ``lam * makespan + sum w C`` from its start."""
    wk = w[: len(busy)]
    short = min_makespan_partition(busy, machines)
    outs = tradeoff_partitions(busy, machines, wk, short)
    assert len(outs) == len(TRADEOFF_LAMBDAS)
    scale = sum(wk)
    for lam, before, after in zip(TRADEOFF_LAMBDAS, [short, *outs[:-1]], outs, strict=True):
        _assert_partition(after, len(busy), machines)
        cost = [
            lam * scale * _makespan(busy, q) + _smith_cost(busy, wk, q) for q in (before, after)
        ]
        assert cost[1] <= cost[0] + 1e-9 * max(1.0, cost[0])
    assert outs == tradeoff_partitions(busy, machines, wk, short)  # deterministic


def test_min_makespan_beats_lpt_on_the_classic_bad_case() -> None:
    """LPT's worst case (4/3 - 1/(3m)): jobs 2m-1, 2m-1, ..., m+1, m+1, m, m, m."""
    m = 3
    busy = [5.0, 5.0, 4.0, 4.0, 3.0, 3.0, 3.0]
    assert _makespan(busy, lpt_partition(busy, m)) == 11.0
    assert _makespan(busy, min_makespan_partition(busy, m)) == 9.0
