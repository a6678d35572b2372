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
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.model.instance import Instance
from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData, build_solution, plan_data
from planner.routing.schedules import final_schedules
from planner.routing.search import accepts, is_new_best, local_search, neighbour_lists, perturb
from planner.routing.state import RouteState
from planner.solvers.budget import Budget
from planner.solvers.greedy import GreedyParams, solve_greedy
from planner.solvers.params import at_least, parse_params
from planner.solvers.progress import report as report_progress
from planner.solvers.result import SolveResult, make_result

#: Nearest parking points considered per stop by the local search.
NEIGHBOURS = 12
#: Share of the time the one-truck path case gives OR-Tools before our ILS polishes.
TSP_SHARE = 0.5
#: Initial acceptance threshold as a fraction of |best score| (shrinks to 0).
ACCEPT_FRACTION = 0.002
#: Share of the time limit the search may use; the rest is kept for the final schedules.
SEARCH_SHARE = 0.97


@dataclass(frozen=True)
class HeuristicParams:
    """Parameters of :func:`solve_heuristic`.

    Attributes
    ----------
    max_iterations
        ILS rounds; ``None`` runs until the time limit. Given, the run is deterministic
        (the clock no longer decides anything) and the OR-Tools path case is skipped.
    tsp
        ``False``: use the ILS even on the one-truck path case instead of OR-Tools.
    neighbours
        Nearest parking points per stop in the granular local search.
    schedules
        ``False``: keep the default stop schedules instead of choosing each stop's for its
        place in its route.
    """

    max_iterations: int | None = None
    tsp: bool = True
    neighbours: int = NEIGHBOURS
    schedules: bool = True

    def __post_init__(self) -> None:
        at_least("max_iterations", self.max_iterations, 0)
        at_least("neighbours", self.neighbours, 1)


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
    budget: Budget | None = None,
    max_iterations: int | None = None,
    stats: IlsStats | None = None,
    neighbours: list[list[int]] | None = None,
    on_best: Callable[[float, list[list[int]]], None] | None = None,
    patience: int | None = None,
) -> tuple[float, bool, list[list[int]]]:
    """Best ``(score, balanced, routes)`` found by ILS from ``routes`` within ``budget``.

    ``budget`` (None: no time limit) also times ``stats.history`` (its elapsed seconds),
    so a solver passes the budget it started with. With ``patience`` the search stops
    after that many rounds without a new best.
    """
    stats = stats if stats is not None else IlsStats()
    budget = budget if budget is not None else Budget(math.inf)
    near = neighbours if neighbours is not None else neighbour_lists(data, NEIGHBOURS)
    state = RouteState(data, routes)
    stats.priced += local_search(state, near, rng, budget=budget)
    cur_s, cur_v = state.score(), state.violation()
    cur = state.stops()
    best_s, best_v, best = cur_s, cur_v, [list(r) for r in cur]
    stats.history.append((budget.elapsed(), best_s))
    if best_v <= SEARCH_BALANCE_EPS_MIN:
        report_progress(incumbent=best_s)
    n = data.n_parking
    rest = Budget.until(budget.deadline, budget.clock)  # what the rounds have left
    rounds = 0
    last_best = 0
    while n >= 2:
        if max_iterations is not None and rounds >= max_iterations:
            break
        if patience is not None and rounds - last_best >= patience:
            break
        if budget.done():
            break
        rounds += 1
        report_progress(iterations=stats.rounds + rounds)
        progress = rounds / max_iterations if max_iterations else _progress(rest)
        strength = int(rng.integers(1, 2 + min(4, n // 8)))
        touched = perturb(state, near, rng, strength)
        stats.priced += local_search(state, near, rng, budget=budget, active=touched)
        s, v = state.score(), state.violation()
        if is_new_best(s, v, best_s, best_v):
            best_s, best_v, best = s, v, state.stops()
            last_best = rounds
            stats.history.append((budget.elapsed(), best_s))
            report_progress(incumbent=best_s)
            if on_best is not None:
                on_best(best_s, best)
        threshold = ACCEPT_FRACTION * abs(best_s) * max(0.0, 1.0 - progress)
        if accepts(s, v, cur_s, cur_v, threshold):
            cur_s, cur_v, cur = s, v, state.stops()
        else:
            _restore(state, cur)
    stats.rounds += rounds
    return best_s, best_v <= SEARCH_BALANCE_EPS_MIN, best


def _progress(budget: Budget) -> float:
    """Share of ``budget`` used so far (0 for an unlimited one)."""
    return budget.elapsed() / max(budget.seconds, 1e-9)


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
    params: Mapping[str, Any] | HeuristicParams | None = None,
) -> SolveResult:
    """Greedy start, then iterated local search (see the module docstring and
    :class:`HeuristicParams`)."""
    opts = parse_params(HeuristicParams, params, "heuristic")
    budget = Budget(time_limit)
    search = budget.first(SEARCH_SHARE)
    data = plan_data(instance)
    max_iter = opts.max_iterations
    if opts.tsp and is_path_problem(instance) and data.n_parking > 3 and max_iter is None:
        return _solve_path(instance, data, budget, search, seed)
    greedy = solve_greedy(
        instance, time_limit=max(0.05, 0.1 * time_limit), seed=seed, params=GreedyParams()
    )
    routes = routes_of(data, greedy.solution)
    rng = np.random.default_rng(seed)
    stats = IlsStats()
    near = neighbour_lists(data, opts.neighbours)
    score, balanced, best = iterated_local_search(
        data, routes, rng, budget=search, max_iterations=max_iter, stats=stats, neighbours=near
    )
    if not balanced and greedy.evaluation.feasible:
        best, score = routes, greedy.evaluation.score
    default_score = score
    score, schedules = final_schedules(
        data, best, score, polish=opts.schedules, budget=budget, deterministic=max_iter is not None
    )
    solution = build_solution(data, best, method="heuristic", schedules=schedules)
    return make_result(
        instance,
        solution,
        method="heuristic",
        seed=seed,
        started=budget,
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
    instance: Instance, data: PlanData, budget: Budget, search: Budget, seed: int
) -> SolveResult:
    """One truck, length-only score: OR-Tools GLS for half the time, then our ILS from it."""
    from planner.routing.tsp import solve_tsp_path

    # A point at the start itself (a TSPLIB tour's first city) goes first; leaving it out
    # of the path model spares GLS a zero-length arc, which measurably slows it down.
    at_start = [p for p in range(data.n_parking) if data.from_start[0, p] <= 1e-12]
    rest = [p for p in range(data.n_parking) if p not in at_start[:1]]
    idx = np.array(rest, dtype=int)
    half = TSP_SHARE * search.left()
    sub = solve_tsp_path(
        data.travel[np.ix_(idx, idx)],
        data.from_start[0, idx],
        data.to_end[0, idx],
        time_limit=max(0.1, half),
        seed=seed,
    )
    order = at_start[:1] + [rest[i] for i in sub]
    gls_score = RouteState(data, [order]).score()
    stats = IlsStats(history=[(search.elapsed(), gls_score)])
    score, _, best = iterated_local_search(
        data, [order], np.random.default_rng(seed), budget=search, stats=stats
    )
    if score < gls_score:
        score, best = gls_score, [order]
    solution = build_solution(data, best, method="heuristic")
    return make_result(
        instance,
        solution,
        method="heuristic",
        seed=seed,
        started=budget,
        claimed_score=score,
        iterations=stats.rounds,
        history=tuple(stats.history),
        info={"tsp": "ortools-gls+ils", "gls_score": gls_score, "finite": math.isfinite(score)},
    )
