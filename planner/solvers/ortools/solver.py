"""``-m ortools``: OR-Tools' routing solver on a linearised model, re-scored exactly.

1. :func:`~planner.solvers.greedy.solve_greedy` gives a start plan and the route-time
   estimate of the balance window. Its sweep rotation is seeded, so ``seed`` picks the
   start plan (seed 0: no rotation); OR-Tools' routing search itself has no random seed.
2. The model of :mod:`planner.solvers.ortools.model` (the decay's steep lines, or with
   ``tangents`` its tangents at the start plan) is searched by OR-Tools with the named
   first-solution strategy (``GREEDY``: from the greedy plan) and metaheuristic, aiming
   every route time at a balance window.
3. Each round's routes are priced by :func:`~planner.planning.plan_data.plan_objective`
   (the evaluator's arithmetic, clip included); an unbalanced plan also gets
   :func:`~planner.solvers.greedy.repair_balance`. Up to ``rounds`` rounds run, each from
   the best plan (re-linearised there with ``tangents``); while the best plan is
   unbalanced the window is re-centred on it first.
4. The best plan by (balanced, score), the greedy start included, becomes a solution with
   default stop schedules (or, with ``schedules``, each stop's schedule chosen for its
   place) and is scored by the evaluator (``make_result``): OR-Tools' objective is never
   the score. No balanced plan: the status is ``NOT_FOUND``.

Deterministic for a seed when ``solution_limit`` ends every round before the clock does.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

from planner.model.instance import Instance
from planner.planning.plan_data import PlanData, build_solution, plan_data, plan_objective
from planner.routing.schedules import final_schedules
from planner.solvers.budget import Budget, stop_requested
from planner.solvers.greedy import repair_balance, solve_greedy
from planner.solvers.ortools.model import (
    Linearisation,
    RoutingModel,
    Scales,
    build_model,
    linearise,
    read_routes,
    to_index_routes,
)
from planner.solvers.params import ParamError, above, at_least, parse_params
from planner.solvers.progress import report as report_progress
from planner.solvers.result import SolveResult, make_result

#: ``first_solution`` value that starts from the greedy plan instead of an OR-Tools strategy.
GREEDY_START = "GREEDY"
FIRST_SOLUTIONS = (
    GREEDY_START,
    *(k for k, _ in routing_enums_pb2.FirstSolutionStrategy.Value.items() if k != "UNSET"),
)
METAHEURISTICS = tuple(
    k for k, _ in routing_enums_pb2.LocalSearchMetaheuristic.Value.items() if k != "UNSET"
)
#: Share of the time limit the greedy start may use (its first sweep always completes).
START_SHARE = 0.05
#: Share of the time limit OR-Tools may search; the rest covers converting and scoring.
SEARCH_SHARE = 0.95
Window = tuple[float, float] | None


@dataclass(frozen=True)
class OrtoolsParams:
    """Parameters of :func:`solve_ortools`.

    Attributes
    ----------
    first_solution
        ``GREEDY`` (start from the greedy plan) or an OR-Tools ``FirstSolutionStrategy``
        name (``PATH_CHEAPEST_ARC``, ``PARALLEL_CHEAPEST_INSERTION``, ...) for round 1.
    metaheuristic
        An OR-Tools ``LocalSearchMetaheuristic`` name.
    rounds
        OR-Tools searches in a row, sharing the time; each starts from the best plan.
    tangents
        Linearise each round at its start plan (tangents of the clipped decay: exact
        there, a majorise-minimise step) instead of the steep lines (the decay without
        its clip, exact only before the horizon). Off by default: at 10 s on a
        300-stop instance whose routes run far past the horizon the steep lines scored
        better (docs/heuristics.md), because a flat line gives no reason to bring a late
        customer back before the horizon.
    solution_limit
        Stop each round after this many OR-Tools solutions (``None``: the clock only).
    time_scale
        Integer time units per minute (OR-Tools needs integer times).
    cost_scale
        Integer cost units per score unit (and slopes: units per score unit per minute).
    travel_weight
        Extra arc cost per minute driven, in score units: a guide for arc-based
        penalties (guided local search penalises costly arcs); 0 keeps the model's aim.
    balance_weight
        Slope of the balance window's soft bounds, as a multiple of all stops' slopes.
    schedules
        ``True``: once the routes are fixed, give each stop the schedule that suits its
        place in its route (:func:`planner.routing.schedules.final_schedules`, as the
        heuristic does); ``False``: the default schedules OR-Tools priced.
    """

    first_solution: str = GREEDY_START
    metaheuristic: str = "GUIDED_LOCAL_SEARCH"
    rounds: int = 1
    tangents: bool = False
    solution_limit: int | None = None
    time_scale: float = 1000.0
    cost_scale: float = 1e7
    travel_weight: float = 0.0
    balance_weight: float = 10.0
    schedules: bool = False

    def __post_init__(self) -> None:
        if self.first_solution not in FIRST_SOLUTIONS:
            raise ParamError("first_solution", f"must be one of {', '.join(FIRST_SOLUTIONS)}")
        if self.metaheuristic not in METAHEURISTICS:
            raise ParamError("metaheuristic", f"must be one of {', '.join(METAHEURISTICS)}")
        at_least("rounds", self.rounds, 1)
        at_least("solution_limit", self.solution_limit, 1)
        above("time_scale", self.time_scale, 0.0)
        above("cost_scale", self.cost_scale, 0.0)
        at_least("travel_weight", self.travel_weight, 0.0)
        above("balance_weight", self.balance_weight, 0.0)


@dataclass
class Best:
    """The best plan so far by (balanced, score), and what the search did."""

    routes: list[list[int]]
    score: float
    balanced: bool
    source: str = "greedy"
    solutions: int = 0
    history: list[tuple[float, float]] = field(default_factory=list)

    def offer(self, data: PlanData, routes: list[list[int]], source: str) -> None:
        """Keep ``routes`` if they are better (priced exactly, with default schedules)."""
        score, balanced = plan_objective(data, routes)
        if (balanced, score) > (self.balanced, self.score):
            self.routes, self.score, self.balanced, self.source = routes, score, balanced, source


def solve_ortools(
    instance: Instance,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | OrtoolsParams | None = None,
) -> SolveResult:
    """OR-Tools' routing search on the model of :mod:`planner.solvers.ortools.model`,
    started from (and never worse than) the greedy plan; see the module docstring."""
    opts = parse_params(OrtoolsParams, params, "ortools")
    budget = Budget(time_limit)
    data = plan_data(instance)
    start = solve_greedy(instance, time_limit=START_SHARE * time_limit, seed=seed).solution
    index = instance.parking_index
    greedy = [[index[p] for p in r.stops] for r in start.routes]
    best = Best(greedy, *plan_objective(data, greedy))
    best.history.append((budget.elapsed(), best.score))
    window = _search(data, opts, best, budget) if data.n_parking else None
    score, schedules = final_schedules(
        data, best.routes, best.score, polish=opts.schedules, budget=budget,
        deterministic=opts.solution_limit is not None,
    )  # fmt: skip
    solution = build_solution(data, best.routes, method="ortools", schedules=schedules)
    info = {"plan": best.source, "rounds": opts.rounds, "window_min": window and list(window)}
    return make_result(
        instance, solution, method="ortools", seed=seed, started=budget,
        claimed_score=score, iterations=best.solutions, history=tuple(best.history),
        info=info,
    )  # fmt: skip


def _search(data: PlanData, opts: OrtoolsParams, best: Best, budget: Budget) -> Window:
    """Up to ``opts.rounds`` OR-Tools searches, each from the best plan (with
    ``opts.tangents`` linearised at it: majorise-minimise, see
    :mod:`planner.solvers.ortools.model`). The time is shared evenly; once a round leaves
    the model unchanged (same lines, same window) the next round is the last and gets all
    that is left. Returns the last window."""
    search = budget.first(SEARCH_SHARE)
    scales = Scales(opts.time_scale, opts.cost_scale)
    window = _window(data, best.routes)
    lines = linearise(data, best.routes if opts.tangents else None)
    todo, first = opts.rounds, True
    while todo > 0 and not search.done():
        found = _round(data, opts, scales, best, lines, window, search, todo, first=first)
        todo, first = todo - 1, False
        if found is not None:
            best.offer(data, found, "ortools")
            if not best.balanced:
                best.offer(data, repair_balance(data, found), "ortools+repair")
        best.history.append((budget.elapsed(), best.score))
        if best.balanced:
            report_progress(incumbent=best.score)
        new_lines = linearise(data, best.routes if opts.tangents else None)
        new_window = window if best.balanced else _window(data, best.routes)
        if new_window == window and all(
            np.array_equal(x, y) for x, y in zip(lines.slopes, new_lines.slopes, strict=True)
        ):
            todo = min(todo, 1)
        lines, window = new_lines, new_window
    return window


def _window(data: PlanData, routes: Sequence[Sequence[int]]) -> Window:
    """Route-time window ``[low, (1+tol)·low]`` (minutes) with ``routes``' mean route time
    at its centre; ``None`` where the instance has no balance rule (or one truck)."""
    tol = data.instance.balance_tolerance
    if tol is None or data.n_trucks < 2:
        return None
    mean = sum(data.route_time(v, r) for v, r in enumerate(routes)) / data.n_trucks
    low = 2.0 * mean / (2.0 + tol)
    return low, (1.0 + tol) * low


def _round(
    data: PlanData,
    opts: OrtoolsParams,
    scales: Scales,
    best: Best,
    lines: Linearisation,
    window: Window,
    search: Budget,
    todo: int,
    *,
    first: bool,
) -> list[list[int]] | None:
    """One OR-Tools search of a ``todo``-th of what is left of ``search``, counted after the
    model is built (on 1,000 parking points building it takes seconds: counted before, a
    10 s limit ran 10.2-12.7 s); its routes, or ``None`` if it found none."""
    model = build_model(
        data, scales, lines, travel_weight=opts.travel_weight, window=window,
        balance_weight=opts.balance_weight,
    )  # fmt: skip
    own_start = first and opts.first_solution != GREEDY_START
    sp = _search_parameters(opts, max(0.001, search.left()) / todo, own_start=own_start)
    _watch(model, data, best)
    routing = model.routing
    if own_start:
        assignment = routing.SolveWithParameters(sp)
    else:
        routing.CloseModelWithParameters(sp)
        initial = routing.ReadAssignmentFromRoutes(to_index_routes(model, best.routes), True)
        assignment = (
            routing.SolveWithParameters(sp)
            if initial is None
            else routing.SolveFromAssignmentWithParameters(initial, sp)
        )
    return None if assignment is None else read_routes(model, assignment)


def _search_parameters(
    opts: OrtoolsParams, seconds: float, *, own_start: bool
) -> pywrapcp.RoutingSearchParameters:
    """OR-Tools' search parameters: strategy (``AUTOMATIC`` when a start plan is given,
    used only if it could not be read), metaheuristic and limits."""
    sp = pywrapcp.DefaultRoutingSearchParameters()
    strategy = opts.first_solution if own_start else "AUTOMATIC"
    sp.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.Value.Value(strategy)
    sp.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.Value.Value(
        opts.metaheuristic
    )
    sp.time_limit.FromMilliseconds(max(1, int(seconds * 1000)))
    if opts.solution_limit is not None:
        sp.solution_limit = opts.solution_limit
    return sp


def _watch(model: RoutingModel, data: PlanData, best: Best) -> None:
    """At every OR-Tools solution: price its routes exactly (``plan_objective``, the clip
    included) and keep them if they beat the best, so a plan the linearised cost ranks
    below OR-Tools' final one is not lost; show the best on the live status line; end the
    search on a stop request (Ctrl-C)."""
    routing = model.routing

    def on_solution() -> None:
        best.solutions += 1
        if stop_requested():
            routing.solver().FinishCurrentSearch()
        routes = []
        for v in range(routing.vehicles()):
            route, index = [], routing.NextVar(routing.Start(v)).Value()
            while not routing.IsEnd(index):
                route.append(int(model.manager.IndexToNode(index)))
                index = routing.NextVar(index).Value()
            routes.append(route)
        best.offer(data, routes, "ortools")
        if best.balanced:
            report_progress(incumbent=best.score, iterations=best.solutions)

    routing.AddAtSolutionCallback(on_solution)
