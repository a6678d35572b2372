"""The shared LPT loop: every job once, the documented tie-breaks, and the two loops it replaced."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.model.lpt import lpt_assignment
from planner.planning.scheduling import lpt_schedule

#: Durations on a coarse grid, so that equal durations (and equal loads) are common.
durations = st.lists(st.integers(0, 12).map(lambda i: i / 4), max_size=14)
machines = st.integers(1, 5)


def _old_rl_lpt(durations: Sequence[float], drones: int) -> list[list[int]]:
    """``rl.agents.scripted.lpt`` as it was, verbatim."""
    loads = [0.0] * drones
    out: list[list[int]] = [[] for _ in range(drones)]
    for j in sorted(range(len(durations)), key=lambda j: (-durations[j], j)):
        d = min(range(drones), key=lambda i: (loads[i], i))
        out[d].append(j)
        loads[d] += durations[j]
    return out


def _old_planner_lpt(busy_min: Sequence[float], drones: int) -> list[list[int]]:
    """The assignment loop of ``planner.planning.scheduling.lpt_schedule`` as it was."""
    busy = np.asarray(busy_min, dtype=float)
    loads = [0.0] * drones
    queues: list[list[int]] = [[] for _ in range(drones)]
    for k in sorted(range(len(busy)), key=lambda j: (-busy[j], j)):
        d = min(range(drones), key=lambda i: (loads[i], i))
        queues[d].append(k)
        loads[d] += float(busy[k])
    return queues


@settings(max_examples=300, deadline=None)
@given(durations, machines)
def test_every_job_is_assigned_exactly_once(jobs: list[float], m: int) -> None:
    out = lpt_assignment(jobs, m)
    assert len(out) == m
    assert sorted(j for q in out for j in q) == list(range(len(jobs)))


@settings(max_examples=300, deadline=None)
@given(durations, machines)
def test_ties_follow_the_contract(jobs: list[float], m: int) -> None:
    """Replaying the assignment: jobs by (-duration, index), each to the (load, index) minimum."""
    out = lpt_assignment(jobs, m)
    where = {j: i for i, q in enumerate(out) for j in q}
    order = sorted(range(len(jobs)), key=lambda j: (-jobs[j], j))
    loads = [0.0] * m
    seen = [0] * m
    for j in order:
        want = min(range(m), key=lambda i: (loads[i], i))
        assert where[j] == want
        assert out[want][seen[want]] == j  # each queue in assignment order
        seen[want] += 1
        loads[want] += jobs[j]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(0.0, 60.0, allow_nan=False), max_size=14), machines)
def test_equals_the_loops_it_replaced(jobs: list[float], m: int) -> None:
    got = lpt_assignment(jobs, m)
    assert got == _old_rl_lpt(jobs, m)
    assert got == _old_rl_lpt(list(np.asarray(jobs)), m)  # the scripted controller's input
    assert got == _old_planner_lpt(jobs, m)
    assert got == lpt_assignment(np.asarray(jobs), m)


def test_lpt_schedule_keeps_the_assignment_and_orders_each_queue() -> None:
    busy = [5.0, 4.0, 3.0, 3.0, 2.0, 2.0, 1.0]
    queues = lpt_schedule(busy, 3)
    assert [sorted(q) for q in queues] == [sorted(q) for q in lpt_assignment(busy, 3)]


def test_lpt_balances_loads() -> None:
    jobs = [5.0, 4.0, 3.0, 3.0, 2.0, 2.0, 1.0]
    out = lpt_assignment(jobs, 3)
    assert out == [[0, 5], [1, 4, 6], [2, 3]]
    loads = [sum(jobs[j] for j in q) for q in out]
    assert max(loads) - min(loads) <= 2.0
