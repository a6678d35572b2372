"""Monte Carlo tree search over route construction (``-m mcts``), with polished rollouts.

The search alternates two phases until the time limit:

1. *Intensify*: the heuristic's iterated local search (:mod:`planner.solvers.heuristic`)
   from the incumbent, until it has gone ``patience`` rounds without a new best. The
   first incumbent is the greedy plan (or the MIP's plan on small instances, when
   ``planner.solvers.mip.solver`` exists and beats it, time-limited).
2. *Explore*: UCT over route construction (:class:`planner.routing.tree.TreeSearch`),
   seeded with the incumbent's action path as its first rollout; node = partial plan
   with the paper's per-truck state ``(parking point, score so far, clock)``, action =
   next parking point of the truck whose clock is earliest, rollouts by the softmax
   reward-per-minute policy (guided by the incumbent or free), every rollout polished
   by local search, values normalised to ``[0, 1]``. A rollout that beats the incumbent
   sends the search back to phase 1 from it.

So MCTS spends its time like the heuristic while that still improves, and on tree
search once it has stagnated. Finally each stop of the best plan gets the schedule that
suits its place in its route (:func:`planner.routing.schedules.final_schedules`, as in
the heuristic). The result is never worse than the warm start, and a MIP warm start is
returned as the MIP scheduled it when nothing beats it.

Deterministic for a seed when ``params['max_iterations']`` (tree iterations) is given:
the ILS phases then run at most ``params['warm_iterations']`` rounds each.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from planner.model.instance import Instance
from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData, build_solution, plan_data
from planner.routing.schedules import final_schedules
from planner.routing.state import RouteState
from planner.routing.tree import TreeSearch
from planner.solvers.greedy import solve_greedy
from planner.solvers.heuristic import IlsStats, iterated_local_search, routes_of
from planner.solvers.result import SolveResult, make_result

DEFAULTS: dict[str, float] = {
    "patience": 150,
    "candidates": 6,
    "widen": 0.5,
    "exploration": 0.4,
    "temperature": 0.15,
    "deviations": 3.0,
    "guided_share": 0.5,
    "rollout_k": 5,
    "warm_iterations": 50,
    "mip_max_parking": 8,
    "mip_share": 0.2,
}


def solve_mcts(
    instance: Instance,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | None = None,
) -> SolveResult:
    """Intensify / explore until the time limit (see the module docstring).

    ``params``: ``max_iterations`` (tree iterations; deterministic), ``warm_iterations``
    (ILS rounds per phase in that mode), ``patience`` (ILS rounds without a new best
    before exploring) and the tree's knobs in :data:`DEFAULTS`.
    """
    started = time.perf_counter()
    params = dict(params or {})
    opts = {k: float(params.get(k, v)) for k, v in DEFAULTS.items()}
    data = plan_data(instance)
    deadline = started + 0.97 * time_limit
    max_iter = params.get("max_iterations")
    rounds = None if max_iter is None else int(opts["warm_iterations"])
    rng = np.random.default_rng(seed)
    history: list[tuple[float, float]] = []
    stats = IlsStats()
    info: dict[str, Any] = {}
    start_s, start_routes, mip = _start(instance, data, seed, opts, max_iter, time_limit, info)
    search = TreeSearch(data, rng, opts)

    def intensify(routes: list[list[int]], first: bool) -> tuple[float, list[list[int]]] | None:
        before = len(stats.history)
        score, ok, best = iterated_local_search(
            data,
            routes,
            rng,
            deadline=deadline,
            max_iterations=rounds,
            started=started,
            stats=stats,
            neighbours=search.near,
            patience=int(opts["patience"]),
        )
        top = max((h[1] for h in history), default=-math.inf)
        history.extend(h for h in stats.history[before:] if h[1] > top + 1e-9)
        return (score, best) if ok or first else None

    warm = intensify(start_routes, True)
    assert warm is not None
    warm_s, warm_routes = warm
    if warm_s < start_s or RouteState(data, warm_routes).violation() > SEARCH_BALANCE_EPS_MIN:
        warm_s, warm_routes = start_s, start_routes
    info["warm_score"] = warm_s
    search.seed(warm_routes, warm_s)
    iterations = 0
    phases = 1
    while data.n_parking > 1 and time.perf_counter() < deadline:
        if max_iter is not None and iterations >= int(max_iter):
            break
        iterations += 1
        if not search.iterate(deadline):
            continue
        history.append((time.perf_counter() - started, search.best_score))
        phases += 1
        better = intensify(search.best_routes, False)
        if better is not None and better[0] > search.best_score + 1e-9:
            search.adopt(better[0], better[1])
    score, routes = search.best_score, search.best_routes
    if score < warm_s:
        score, routes = warm_s, warm_routes
    info["default_schedule_score"] = score
    score, schedules = final_schedules(
        data, routes, score, params, started=started, time_limit=time_limit,
        deterministic=max_iter is not None,
    )  # fmt: skip
    info["polished_stops"] = len(schedules)
    solution = build_solution(data, routes, method="mcts", schedules=schedules)
    if mip is not None and mip.evaluation.score > score + 1e-9:
        # default_schedule_score / polished_stops then describe the search's plan
        solution = replace(mip.solution, method="mcts")
        score = mip.evaluation.score
        info["returned"] = "mip warm start"
        history.append((time.perf_counter() - started, score))
    info.update(
        polished=search.polished,
        tree_nodes=search.nodes,
        ils_rounds=stats.rounds,
        ils_phases=phases,
        moves_priced=search.priced + stats.priced,
    )
    return make_result(
        instance,
        solution,
        method="mcts",
        seed=seed,
        started=started,
        claimed_score=score,
        iterations=iterations,
        history=tuple(history),
        info=info,
    )


def _start(
    instance: Instance,
    data: PlanData,
    seed: int,
    opts: dict[str, float],
    max_iter: Any,
    budget: float,
    info: dict[str, Any],
) -> tuple[float, list[list[int]], SolveResult | None]:
    """The first incumbent: the heuristic's greedy start, or the MIP's plan if better.

    Also returns the MIP's result when it ran (its own stop schedules may score more than
    the default schedules the search prices routes with), to be compared at the end.
    """
    greedy = solve_greedy(instance, time_limit=max(0.05, 0.1 * budget), seed=seed)
    routes = routes_of(data, greedy.solution)
    score = RouteState(data, routes).score()
    info["greedy_score"] = greedy.evaluation.score
    info["warm"] = "heuristic"
    mip = _try_mip(instance, data, opts, max_iter, budget)
    if mip is None:
        return score, routes, None
    info["mip_score"] = mip[2].evaluation.score
    if mip[0] > score + 1e-9:
        score, routes = mip[0], mip[1]
        info["warm"] = "mip"
    return score, routes, mip[2]


def _try_mip(
    instance: Instance, data: PlanData, opts: dict[str, float], max_iter: Any, budget: float
) -> tuple[float, list[list[int]], SolveResult] | None:
    """The MIP's plan on small instances, when ``planner.solvers.mip.solver`` exists (else None)."""
    if max_iter is not None or data.n_parking > opts["mip_max_parking"]:
        return None
    try:
        from planner.solvers.mip.solver import solve_mip
    except ImportError:
        return None
    result = solve_mip(instance, time_limit=max(0.5, opts["mip_share"] * budget), seed=0, params={})
    if not result.evaluation.feasible:
        return None
    routes = routes_of(data, result.solution)
    state = RouteState(data, routes)
    # The MIP may schedule stops differently: the search continues from the score of its
    # routes with default schedules (-inf when only the MIP's schedules balance them), and
    # the MIP's own plan is kept for the end.
    score = state.score() if state.violation() <= SEARCH_BALANCE_EPS_MIN else -math.inf
    return score, routes, result
