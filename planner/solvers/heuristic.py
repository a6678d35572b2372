"""The heuristic solver (``-m heuristic``): greedy start, then iterated local search.

1. Start from :func:`planner.solvers.greedy.solve_greedy`'s balanced plan.
2. Local search with the granular moves of :mod:`planner.routing.search` on the spec's
   true objective (decayed reward, weighted times); time balance is a hard constraint:
   moves are ranked by balance excess first, so an unbalanced plan is repaired first.
3. Iterate: perturb the current plan (random segment relocations near random stops,
   sometimes a double bridge), search again from the touched stops, keep the best
   balanced plan, and accept the new plan when it is balanced and within a shrinking
   threshold of the current one.
4. Give each stop of the best plan the schedule that suits its place in its route
   (:func:`planner.routing.schedules.polish_schedules`; the search itself prices the
   default schedules).

The one-truck special case with a pure makespan objective (no reward, no delivery
weight, e.g. a TSPLIB import) is a shortest Hamiltonian path: it is solved by
OR-Tools' guided local search (:mod:`planner.routing.tsp`).

Deterministic for a seed when ``params['max_iterations']`` (ILS rounds) stops it first.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.model.instance import Instance
from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData, build_solution, plan_data
from planner.routing.schedules import final_schedules
from planner.routing.search import local_search, neighbour_lists, perturb
from planner.routing.state import RouteState
from planner.solvers.greedy import solve_greedy
from planner.solvers.result import SolveResult, make_result

#: Nearest parking points considered per stop by the local search.
NEIGHBOURS = 12
#: Share of the time the one-truck path case gives OR-Tools before our ILS polishes.
TSP_SHARE = 0.5
#: Initial acceptance threshold as a fraction of |best score| (shrinks to 0).
ACCEPT_FRACTION = 0.002


@dataclass
class IlsStats:
    """What an ILS run did: rounds, priced moves and the best-so-far curve."""

    rounds: int = 0
    priced: int = 0
    history: list[tuple[float, float]] = field(default_factory=list)


def iterated_local_search(
    data: PlanData,
    routes: Sequence[Sequence[int]],
    rng: np.random.Generator,
    *,
    deadline: float,
    max_iterations: int | None = None,
    started: float | None = None,
    stats: IlsStats | None = None,
    neighbours: list[list[int]] | None = None,
    on_best: Callable[[float, list[list[int]]], None] | None = None,
    descent_deadline: float | None = None,
    patience: int | None = None,
) -> tuple[float, bool, list[list[int]]]:
    """Best ``(score, balanced, routes)`` found by ILS from ``routes`` before ``deadline``.

    The first descent may run on to ``descent_deadline`` (default ``deadline``); with
    ``patience`` the search stops after that many rounds without a new best.
    """
    stats = stats if stats is not None else IlsStats()
    started = time.perf_counter() if started is None else started
    near = neighbours if neighbours is not None else neighbour_lists(data, NEIGHBOURS)
    state = RouteState(data, routes)
    first = deadline if descent_deadline is None else max(deadline, descent_deadline)
    stats.priced += local_search(state, near, rng, deadline=first)
    cur_s, cur_v = state.score(), state.violation()
    cur = state.stops()
    best_s, best_v, best = cur_s, cur_v, [list(r) for r in cur]
    stats.history.append((time.perf_counter() - started, best_s))
    n = data.n_parking
    budget_s = max(deadline - time.perf_counter(), 1e-9)
    t0 = time.perf_counter()
    rounds = 0
    last_best = 0
    while n >= 2:
        if max_iterations is not None and rounds >= max_iterations:
            break
        if patience is not None and rounds - last_best >= patience:
            break
        now = time.perf_counter()
        if now > deadline:
            break
        rounds += 1
        progress = rounds / max_iterations if max_iterations else (now - t0) / budget_s
        strength = int(rng.integers(1, 2 + min(4, n // 8)))
        touched = perturb(state, near, rng, strength)
        stats.priced += local_search(state, near, rng, deadline=deadline, active=touched)
        s, v = state.score(), state.violation()
        balanced = v <= SEARCH_BALANCE_EPS_MIN
        if balanced and (best_v > SEARCH_BALANCE_EPS_MIN or s > best_s + 1e-9):
            best_s, best_v, best = s, v, state.stops()
            last_best = rounds
            stats.history.append((time.perf_counter() - started, best_s))
            if on_best is not None:
                on_best(best_s, best)
        threshold = ACCEPT_FRACTION * abs(best_s) * max(0.0, 1.0 - progress)
        if (balanced and s >= cur_s - threshold) or (cur_v > SEARCH_BALANCE_EPS_MIN and v < cur_v):
            cur_s, cur_v, cur = s, v, state.stops()
        else:
            _restore(state, cur)
    stats.rounds += rounds
    return best_s, best_v <= SEARCH_BALANCE_EPS_MIN, best


def _restore(state: RouteState, routes: list[list[int]]) -> None:
    state.set_routes(routes)


def is_path_problem(instance: Instance) -> bool:
    """One truck and a score that only depends on the route length (e.g. TSPLIB)."""
    w = instance.objective
    return len(instance.trucks) == 1 and w.reward == 0 and w.delivery_time == 0


def solve_heuristic(
    instance: Instance,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | None = None,
) -> SolveResult:
    """Greedy start, then iterated local search (see the module docstring).

    ``params``: ``max_iterations`` (ILS rounds; makes the run deterministic),
    ``neighbours`` (granularity, default 12), ``tsp`` (False: use the ILS even on the
    one-truck path case instead of OR-Tools), ``schedules`` (False: keep the default
    stop schedules instead of choosing them for each stop's place in its route).
    """
    started = time.perf_counter()
    params = dict(params or {})
    data = plan_data(instance)
    deadline = started + 0.97 * time_limit
    max_iter = params.get("max_iterations")
    use_tsp = bool(params.get("tsp", True))
    if use_tsp and is_path_problem(instance) and data.n_parking > 3 and max_iter is None:
        return _solve_path(instance, data, started, deadline, seed)
    greedy = solve_greedy(instance, time_limit=max(0.05, 0.1 * time_limit), seed=seed)
    routes = routes_of(data, greedy.solution)
    rng = np.random.default_rng(seed)
    stats = IlsStats()
    near = neighbour_lists(data, int(params.get("neighbours", NEIGHBOURS)))
    score, balanced, best = iterated_local_search(
        data,
        routes,
        rng,
        deadline=deadline,
        max_iterations=None if max_iter is None else int(max_iter),
        started=started,
        stats=stats,
        neighbours=near,
    )
    if not balanced and greedy.evaluation.feasible:
        best, score = routes, greedy.evaluation.score
    default_score = score
    score, schedules = final_schedules(
        data, best, score, params, started=started, time_limit=time_limit,
        deterministic=max_iter is not None,
    )  # fmt: skip
    solution = build_solution(data, best, method="heuristic", schedules=schedules)
    return make_result(
        instance,
        solution,
        method="heuristic",
        seed=seed,
        started=started,
        claimed_score=score,
        iterations=stats.rounds,
        history=tuple(stats.history),
        info={
            "moves_priced": stats.priced,
            "greedy_score": greedy.evaluation.score,
            "default_schedule_score": default_score,
            "polished_stops": len(schedules),
        },
    )


def routes_of(data: PlanData, solution: Any) -> list[list[int]]:
    """Index routes of a :class:`~planner.model.solution.Solution` (one list per truck)."""
    inst = data.instance
    by_truck = {r.truck: r.stops for r in solution.routes}
    return [[inst.parking_index[p] for p in by_truck.get(t.id, ())] for t in inst.trucks]


def _solve_path(
    instance: Instance, data: PlanData, started: float, deadline: float, seed: int
) -> SolveResult:
    """One truck, length-only score: OR-Tools GLS for half the time, then our ILS from it."""
    from planner.routing.tsp import solve_tsp_path

    # A point at the start itself (a TSPLIB tour's first city) goes first; leaving it out
    # of the path model spares GLS a zero-length arc, which measurably slows it down.
    at_start = [p for p in range(data.n_parking) if data.from_start[0, p] <= 1e-12]
    rest = [p for p in range(data.n_parking) if p not in at_start[:1]]
    idx = np.array(rest, dtype=int)
    half = TSP_SHARE * (deadline - time.perf_counter())
    sub = solve_tsp_path(
        data.travel[np.ix_(idx, idx)],
        data.from_start[0, idx],
        data.to_end[0, idx],
        time_limit=max(0.1, half),
        seed=seed,
    )
    order = at_start[:1] + [rest[i] for i in sub]
    gls_score = RouteState(data, [order]).score()
    stats = IlsStats(history=[(time.perf_counter() - started, gls_score)])
    score, _, best = iterated_local_search(
        data, [order], np.random.default_rng(seed), deadline=deadline, started=started, stats=stats
    )
    if score < gls_score:
        score, best = gls_score, [order]
    solution = build_solution(data, best, method="heuristic")
    return make_result(
        instance,
        solution,
        method="heuristic",
        seed=seed,
        started=started,
        claimed_score=score,
        iterations=stats.rounds,
        history=tuple(stats.history),
        info={"tsp": "ortools-gls+ils", "gls_score": gls_score, "finite": math.isfinite(score)},
    )
