"""``-m mcts``: the first incumbent (greedy, or the MIP's plan on small instances), one of
the two designs (:mod:`planner.solvers.mcts.designs`), the final stop schedules."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from planner.model.instance import Instance
from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData, build_solution, plan_data
from planner.routing.schedules import final_schedules
from planner.routing.state import RouteState
from planner.solvers.budget import Budget
from planner.solvers.greedy import GreedyParams, solve_greedy
from planner.solvers.heuristic import SEARCH_SHARE, routes_of
from planner.solvers.mcts.designs import construct_search, perturb_search
from planner.solvers.mcts.params import MctsParams

# At module level, so that importing OR-Tools counts as the solver's import (the registry
# takes that off the time limit), not as time inside the search.
from planner.solvers.mip.solver import MipParams, solve_mip
from planner.solvers.params import parse_params
from planner.solvers.result import SolveResult, make_result

Routes = list[list[int]]


def solve_mcts(
    instance: Instance,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | MctsParams | None = None,
) -> SolveResult:
    """Intensify / explore until the time limit (see the module docstring and
    :class:`MctsParams`)."""
    opts = parse_params(MctsParams, params, "mcts")
    budget = Budget(time_limit)
    data = plan_data(instance)
    rng = np.random.default_rng(seed)
    info: dict[str, Any] = {"design": opts.design}
    start_s, start_routes, mip = _start(instance, data, seed, opts, time_limit, info)
    search = budget.first(SEARCH_SHARE)
    if opts.design == "perturb":
        found = perturb_search(data, opts, rng, search, start_s, start_routes)
    else:
        found = construct_search(data, opts, rng, search, start_s, start_routes)
    score, routes = found.score, found.routes
    info["warm_score"] = found.warm_score
    info["default_schedule_score"] = score
    deterministic = opts.max_iterations is not None
    score, schedules = final_schedules(
        data, routes, score, polish=opts.schedules, budget=budget, deterministic=deterministic
    )
    info["polished_stops"] = len(schedules)
    solution = build_solution(data, routes, method="mcts", schedules=schedules)
    if mip is not None and mip.evaluation.score > score + 1e-9:
        # default_schedule_score / polished_stops then describe the search's plan
        solution = replace(mip.solution, method="mcts")
        score = mip.evaluation.score
        info["returned"] = "mip warm start"
        found.history.append((budget.elapsed(), score))
    info.update(found.counters)
    return make_result(
        instance,
        solution,
        method="mcts",
        seed=seed,
        started=budget,
        claimed_score=score,
        iterations=found.iterations,
        history=tuple(found.history),
        info=info,
    )


def _start(
    instance: Instance,
    data: PlanData,
    seed: int,
    opts: MctsParams,
    time_limit: float,
    info: dict[str, Any],
) -> tuple[float, Routes, SolveResult | None]:
    """The first incumbent: the heuristic's greedy start, or the MIP's plan if better.

    Also returns the MIP's result when it ran (its own stop schedules may score more than
    the default schedules the search prices routes with), to be compared at the end.
    """
    greedy = solve_greedy(
        instance, time_limit=max(0.05, 0.1 * time_limit), seed=seed, params=GreedyParams()
    )
    routes = routes_of(data, greedy.solution)
    score = RouteState(data, routes).score()
    info["greedy_score"] = greedy.evaluation.score
    info["warm"] = "heuristic"
    mip = _try_mip(instance, data, opts, time_limit)
    if mip is None:
        return score, routes, None
    info["mip_score"] = mip[2].evaluation.score
    if mip[0] > score + 1e-9:
        score, routes = mip[0], mip[1]
        info["warm"] = "mip"
    return score, routes, mip[2]


def _try_mip(
    instance: Instance, data: PlanData, opts: MctsParams, time_limit: float
) -> tuple[float, Routes, SolveResult] | None:
    """The MIP's plan on small instances (None on larger ones and with an iteration budget)."""
    if opts.max_iterations is not None or data.n_parking > opts.mip_max_parking:
        return None
    limit = max(0.5, opts.mip_share * time_limit)
    result = solve_mip(instance, time_limit=limit, seed=0, params=MipParams())
    if not result.evaluation.feasible:
        return None
    routes = routes_of(data, result.solution)
    state = RouteState(data, routes)
    # The MIP may schedule stops differently: the search continues from the score of its
    # routes with default schedules (-inf when only the MIP's schedules balance them), and
    # the MIP's own plan is kept for the end.
    score = state.score() if state.violation() <= SEARCH_BALANCE_EPS_MIN else -math.inf
    return score, routes, result
