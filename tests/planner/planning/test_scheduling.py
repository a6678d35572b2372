"""Stop scheduling: exact Pareto sets, clipped candidates, LPT compatibility."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.io.json_io import load_instance
from planner.planning.plan_data import PlanData
from planner.planning.scheduling import (
    MAX_PARTITIONS,
    candidate_schedules,
    count_partitions,
    lpt_schedule,
    pareto_schedules,
    schedule_times,
    set_partitions,
)
from tests.helpers import all_schedules

PAPER_L = Path(__file__).parents[3] / "instances" / "paper-l.json"
flights = st.lists(st.floats(0.5, 12.0), min_size=1, max_size=6)
weights = st.lists(st.floats(0.0, 3.0), min_size=6, max_size=6)


def _all(flight: list[float], h: float, drones: int) -> list[tuple[float, np.ndarray]]:
    return [schedule_times(flight, h, q) for q in all_schedules(len(flight), drones)]


def test_set_partitions_count() -> None:
    for n, d in [(0, 2), (1, 1), (4, 2), (5, 3), (6, 6)]:
        parts = list(set_partitions(n, d))
        assert len(parts) == count_partitions(n, d)
        assert len({tuple(map(tuple, p)) for p in parts}) == len(parts)


def test_lpt_signature_unchanged() -> None:
    queues = lpt_schedule([5.0, 3.0, 2.0], 2)
    duration, offsets = schedule_times([4.0, 2.0, 1.0], 1.0, queues)
    assert duration == 5.0
    assert offsets.shape == (3,)


@settings(max_examples=60, deadline=None)
@given(flights, weights, st.integers(1, 3), st.floats(0.0, 2.0))
def test_pareto_never_worse_than_lpt(
    flight: list[float], w: list[float], drones: int, h: float
) -> None:
    wk = np.array(w[: len(flight)])
    front = pareto_schedules(flight, h, drones, wk)
    lpt_d, lpt_o = schedule_times(flight, h, lpt_schedule(np.array(flight) + h, drones, wk))
    lpt_w = float(wk @ lpt_o)
    assert min(s.duration for s in front) <= lpt_d + 1e-9
    assert min(s.weighted_offsets for s in front) <= lpt_w + 1e-9
    for lam in (0.0, 0.5, 1.0, 5.0, 50.0):
        best = min(lam * s.duration + s.weighted_offsets for s in front)
        assert best <= lam * lpt_d + lpt_w + 1e-9


@settings(max_examples=60, deadline=None)
@given(flights, weights, st.integers(1, 3), st.floats(0.0, 2.0))
def test_pareto_is_exact_and_nondominated(
    flight: list[float], w: list[float], drones: int, h: float
) -> None:
    wk = np.array(w[: len(flight)])
    front = pareto_schedules(flight, h, drones, wk)
    for a, b in itertools.permutations(front, 2):
        assert not (
            a.duration <= b.duration + 1e-12 and a.weighted_offsets <= b.weighted_offsets + 1e-12
        )
    for dur, off in _all(flight, h, drones):  # every schedule is matched or beaten
        wo = float(wk @ off)
        assert any(s.duration <= dur + 1e-9 and s.weighted_offsets <= wo + 1e-9 for s in front)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(0.5, 10.0), min_size=1, max_size=5),
    st.lists(st.floats(0.0, 15.0), min_size=5, max_size=5),
    st.integers(1, 3),
    st.floats(5.0, 40.0),
    st.booleans(),
)
def test_clipped_candidates_cover_every_schedule(
    flight: list[float], reward: list[float], drones: int, horizon: float, same: bool
) -> None:
    """For every arrival time and every schedule, some candidate is as good and not longer."""
    r = np.array(reward[: len(flight)])
    lo, hi = 2.0, 35.0
    cands, exact = candidate_schedules(
        flight,
        1.0,
        drones,
        reward=r,
        reward_weight=1.0,
        delay_weight=0.05,
        horizon=horizon,
        arrive=(lo, hi),
        same_duration=same,
    )
    assert exact

    def value(a: float, off: np.ndarray) -> float:
        c = a + off
        return float(np.sum(r * np.maximum(0.0, 1.0 - c / horizon)) - 0.05 * np.sum(c))

    for dur, off in _all(flight, 1.0, drones):
        for a in np.linspace(lo, hi, 23):
            ok = any(
                (abs(s.duration - dur) < 1e-9 if same else s.duration <= dur + 1e-9)
                and value(a, s.offsets) >= value(a, off) - 1e-9
                for s in cands
            )
            assert ok


@settings(max_examples=50, deadline=None)
@given(flights, weights, st.integers(2, 3), st.floats(0.0, 2.0))
def test_large_stop_candidates_are_timed_exactly_and_hold_the_shortest(
    flight: list[float], w: list[float], drones: int, h: float
) -> None:
    """The fallback (forced with ``max_partitions=0``): valid, priced by schedule_times,
    its shortest candidate as short as brute force, never worse than LPT, deterministic."""
    wk = np.array(w[: len(flight)])
    cands, exact = candidate_schedules(flight, h, drones, weights=wk, max_partitions=0)
    assert not exact or len(flight) == 0
    for s in cands:
        assert sorted(k for q in s.queues for k in q) == list(range(len(flight)))
        assert len(s.queues) == drones
        duration, offsets = schedule_times(flight, h, s.queues)
        assert s.duration == duration
        assert np.array_equal(s.offsets, offsets)
        assert s.weighted_offsets == float(wk @ offsets)
    shortest = min(d for d, _ in _all(flight, h, drones))
    assert abs(min(s.duration for s in cands) - shortest) <= 1e-9
    lpt_d, lpt_o = schedule_times(flight, h, lpt_schedule(np.array(flight) + h, drones, wk))
    assert any(
        s.duration <= lpt_d + 1e-9 and s.weighted_offsets <= float(wk @ lpt_o) + 1e-9 for s in cands
    )
    again, _ = candidate_schedules(flight, h, drones, weights=wk, max_partitions=0)
    assert [s.queues for s in again] == [s.queues for s in cands]


def test_paper_l_large_stops_get_shorter_schedules_deterministically() -> None:
    """On paper-l's stops too large to enumerate the set holds splits shorter than LPT's."""
    inst = load_instance(PAPER_L)
    data = PlanData.build(inst)
    h = inst.drone.handling_min
    d = int(data.drones[0])
    gained = 0.0
    for p, stop in enumerate(data.stops):
        if count_partitions(len(stop.customers), d) <= MAX_PARTITIONS:
            continue
        w = data.job_weights(p)
        front = pareto_schedules(stop.flight_min, h, d, w)
        lpt_d = data.default_schedule(0, p)[1]
        assert front[0].duration <= lpt_d + 1e-9
        gained += lpt_d - front[0].duration
        again = pareto_schedules(stop.flight_min, h, d, w)
        assert [(s.queues, s.duration) for s in again] == [(s.queues, s.duration) for s in front]
    assert gained > 5.0  # minutes over all large stops (10.1 when written)
