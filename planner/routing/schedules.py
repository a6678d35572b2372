"""Stop schedules chosen for their place in the route, once the routes are fixed.

The search prices every stop with its default schedule (LPT split, Smith order; see
:mod:`planner.routing.stops`). Which schedule is best depends on where the stop is: a
stop early in a route delays every later customer by its duration, so a shorter stop
pays off there even when it delivers its own customers a little later; the last stop
only cares about its own deliveries. :func:`polish_schedules` walks each route once from
the first stop, and gives each stop the candidate of its (duration, weighted offsets)
Pareto set (:meth:`~planner.planning.plan_data.PlanData.pareto_schedules`) that maximises
the plan's score
with the stops before it already chosen and the stops after it on their defaults, which
are shifted in time and priced by :meth:`RouteState.segment_value`. The reward clip, the
makespan weight and the time balance are all priced exactly; the default schedule is
always a candidate, so the plan never gets worse.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData
from planner.planning.scheduling import Queues
from planner.routing.budget import TimeBudget, out_of_time
from planner.routing.state import RouteState

#: (truck, parking point) -> queues that replace the default schedule.
Schedules = dict[tuple[int, int], Queues]


def _rest(state: RouteState, v: int, i: int, n: int, shift: float) -> float:
    """Value of stops ``i .. n-1`` of route ``v`` shifted by ``shift`` (0 past the end)."""
    return state.segment_value(v, i, n, shift) if i < n else 0.0


def _stop_value(data: PlanData, p: int, arrive: float, offsets: np.ndarray) -> float:
    """Score of stop ``p``'s deliveries (spec section 5) when the truck arrives at ``arrive``."""
    inst = data.instance
    w = inst.objective
    c = arrive + np.asarray(offsets, dtype=float)
    reward = float(
        np.sum(data.stops[p].reward * np.maximum(0.0, 1.0 - c / inst.reward_decay_horizon_min))
    )
    return w.reward * reward - w.delivery_time * float(np.sum(c))


def polish_schedules(
    data: PlanData, routes: Sequence[Sequence[int]], *, budget: TimeBudget | None = None
) -> tuple[float, Schedules]:
    """Score and per-stop schedules of ``routes`` after one pass of schedule choice.

    Parameters
    ----------
    data
        The planning data.
    routes
        Index routes, one per truck (they are not changed).
    budget
        Once it has run out, the remaining stops keep their defaults (None: no limit).

    Returns
    -------
    score, schedules
        The plan's score with the chosen schedules (the evaluator's arithmetic) and the
        stops whose schedule differs from the default.
    """
    state = RouteState(data, routes)
    chosen: Schedules = {}
    times = state.times()
    values = [c.value for c in state.routes]
    balanced = state.violation() <= SEARCH_BALANCE_EPS_MIN
    for v, cache in enumerate(state.routes):
        table = state.tables[v]
        prefix = 0.0  # value of the stops already decided
        shift = 0.0  # how much later than with defaults the current stop starts
        n = len(cache.stops)
        for i, p in enumerate(cache.stops):
            arrive = cache.arr[i] + shift
            d0 = table.duration[p]
            default = table.value(p, arrive)
            best: tuple[float, float, float, Queues | None] = (0.0, default, d0, None)
            if not out_of_time(budget):
                rest0 = _rest(state, v, i + 1, n, shift)
                for cand in data.pareto_schedules(v, p):
                    extra = cand.duration - d0
                    val = _stop_value(data, p, arrive, cand.offsets)
                    rest = _rest(state, v, i + 1, n, shift + extra)
                    t = list(times)
                    t[v] = cache.time + shift + extra
                    if balanced and state.violation_of(t) > SEARCH_BALANCE_EPS_MIN:
                        continue
                    gain = (val + rest) - (default + rest0)
                    gain -= state.w_makespan * (max(t) - max(times))
                    if gain > best[0] + 1e-9:
                        best = (gain, val, cand.duration, cand.queues)
            _, val, dur, queues = best
            if queues is not None:
                chosen[(v, p)] = queues
                shift += dur - d0
                times[v] = cache.time + shift
            prefix += val
        values[v] = prefix
    score = sum(values) - state.w_makespan * max(times) + state.constant
    return score, chosen


def final_schedules(
    data: PlanData,
    routes: Sequence[Sequence[int]],
    score: float,
    *,
    polish: bool,
    budget: TimeBudget | None,
    deterministic: bool,
) -> tuple[float, Schedules]:
    """The searches' last step: :func:`polish_schedules` on their best ``routes``.

    ``polish=False`` (the solvers' ``schedules`` parameter) keeps the default schedules
    (``score`` unchanged). With an iteration budget (``deterministic``) the pass ignores
    the clock, so that the result does not depend on it; otherwise it stops when
    ``budget`` (the solve's whole time limit) runs out.
    """
    if not polish:
        return score, {}
    return polish_schedules(data, routes, budget=None if deterministic else budget)
