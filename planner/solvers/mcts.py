"""Monte Carlo tree search (``-m mcts``) in two designs, chosen by ``params['design']``.

``perturb`` (the default): the heuristic's iterated local search from the same greedy
start (or the MIP's plan on small instances, when ``planner.solvers.mip.solver`` beats
it), where UCT decides each round's perturbation -- its kind (near / far relocations,
double bridge), strength, source truck and part of that route -- rewarded by the round's
gain per priced move (:mod:`planner.routing.perturb_tree`). Same moves, local search,
acceptance rule and budget as the heuristic; only the perturbation draw is learned.

``construct``: the search alternates two phases until the time limit:

1. *Intensify*: the heuristic's iterated local search (:mod:`planner.solvers.heuristic`)
   from the incumbent, until it has gone ``patience`` rounds without a new best.
2. *Explore*: UCT over route construction (:class:`planner.routing.tree.TreeSearch`),
   seeded with the incumbent's action path as its first rollout; node = partial plan
   with the paper's per-truck state ``(parking point, score so far, clock)``, action =
   next parking point of the truck whose clock is earliest, rollouts by the softmax
   reward-per-minute policy (guided by the incumbent or free), every rollout polished
   by local search, values normalised to ``[0, 1]``. A rollout that beats the incumbent
   sends the search back to phase 1 from it.

So ``construct`` spends its time like the heuristic while that still improves, and on
tree search once it has stagnated (on 150+ parking points it rarely gets there in 10 s).
In both designs each stop of the best plan finally gets the schedule that suits its place
in its route (:func:`planner.routing.schedules.final_schedules`, as in the heuristic). The
result is never worse than the warm start, and a MIP warm start is returned as the MIP
scheduled it when nothing beats it.

Deterministic for a seed when ``params['max_iterations']`` is given (``perturb``: ILS
rounds; ``construct``: tree iterations, the ILS phases then running at most
``params['warm_iterations']`` rounds each; :class:`MctsParams`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from planner.model.instance import Instance
from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData, build_solution, plan_data
from planner.routing.perturb_tree import PerturbTree, WalkClock, WalkStats, tree_guided_ils
from planner.routing.schedules import final_schedules
from planner.routing.search import neighbour_lists
from planner.routing.state import RouteState
from planner.routing.tree import TreeOptions, TreeSearch
from planner.solvers.budget import Budget
from planner.solvers.greedy import GreedyParams, solve_greedy
from planner.solvers.heuristic import (
    ACCEPT_FRACTION,
    NEIGHBOURS,
    SEARCH_SHARE,
    IlsStats,
    iterated_local_search,
    routes_of,
)

# At module level, so that importing OR-Tools counts as the solver's import (the registry
# takes that off the time limit), not as time inside the search.
from planner.solvers.mip.solver import MipParams, solve_mip
from planner.solvers.params import ParamError, at_least, between, parse_params
from planner.solvers.progress import report as report_progress
from planner.solvers.result import SolveResult, make_result

Routes = list[list[int]]
#: The two designs: UCT over the ILS's perturbation choices, or UCT over route construction.
DESIGNS = ("perturb", "construct")


@dataclass(frozen=True)
class MctsParams(TreeOptions):
    """Parameters of :func:`solve_mcts`: the tree's knobs (:class:`TreeOptions`) and these.

    Attributes
    ----------
    max_iterations
        Tree iterations; ``None`` runs until the time limit. Given, the run is
        deterministic and skips the MIP warm start.
    warm_iterations
        ILS rounds per intensification phase when ``max_iterations`` is given.
    patience
        ILS rounds without a new best before the search turns to the tree.
    mip_max_parking
        Largest instance (parking points) on which the MIP is tried as a warm start.
    mip_share
        Share of the time limit the MIP warm start gets (at least 0.5 s).
    schedules
        ``False``: keep the default stop schedules (see :class:`~.heuristic.HeuristicParams`).
    design
        ``"perturb"``: UCT chooses each ILS round's perturbation
        (:mod:`planner.routing.perturb_tree`; ``max_iterations`` counts those rounds);
        ``"construct"``: ILS until it stagnates, then UCT over route construction.
    choice_exploration
        UCT's constant in the perturbation tree.
    choice_discount
        Per-visit discount of the perturbation tree's rewards (1: plain means).
    """

    max_iterations: int | None = None
    warm_iterations: int = 50
    patience: int = 150
    mip_max_parking: int = 8
    mip_share: float = 0.2
    schedules: bool = True
    design: str = "perturb"
    choice_exploration: float = 1.0
    choice_discount: float = 0.99

    def __post_init__(self) -> None:
        at_least("candidates", self.candidates, 1)
        at_least("rollout_k", self.rollout_k, 1)
        for key in ("widen", "exploration", "temperature", "deviations"):
            at_least(key, getattr(self, key), 0)
        between("guided_share", self.guided_share, 0, 1)
        at_least("max_iterations", self.max_iterations, 0)
        at_least("warm_iterations", self.warm_iterations, 0)
        at_least("patience", self.patience, 0)
        at_least("mip_max_parking", self.mip_max_parking, 0)
        between("mip_share", self.mip_share, 0, 1)
        if self.design not in DESIGNS:
            raise ParamError("design", f"must be one of {', '.join(DESIGNS)}, got {self.design!r}")
        at_least("choice_exploration", self.choice_exploration, 0)
        between("choice_discount", self.choice_discount, 0, 1)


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
        found = _perturb_search(data, opts, rng, search, start_s, start_routes)
    else:
        found = _construct_search(data, opts, rng, search, start_s, start_routes)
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


@dataclass
class _Found:
    """What a design's search found: its warm start's and best score and routes, its
    iteration count, best-so-far curve and counters for ``info``."""

    warm_score: float
    score: float
    routes: Routes
    iterations: int
    history: list[tuple[float, float]]
    counters: dict[str, Any]


def _perturb_search(
    data: PlanData,
    opts: MctsParams,
    rng: np.random.Generator,
    budget: Budget,
    start_s: float,
    start_routes: Routes,
) -> _Found:
    """The ILS with UCT-chosen perturbations from the first incumbent, on all of ``budget``;
    the start is kept if the walk's best is unbalanced or worse."""
    tree = PerturbTree(
        data.n_trucks,
        data.n_parking,
        exploration=opts.choice_exploration,
        discount=opts.choice_discount,
    )
    rest = Budget.until(budget.deadline, budget.clock)
    clock = WalkClock(budget, budget.elapsed, lambda: rest.elapsed() / max(rest.seconds, 1e-9))
    stats = WalkStats()
    score, balanced, routes = tree_guided_ils(
        data,
        start_routes,
        rng,
        tree,
        neighbour_lists(data, NEIGHBOURS),
        clock=clock,
        accept_fraction=ACCEPT_FRACTION,
        max_iterations=opts.max_iterations,
        stats=stats,
        on_best=lambda best, _: report_progress(incumbent=best),
        on_round=lambda k: report_progress(iterations=k, phase="tree-ils"),
    )
    if not balanced or score < start_s:
        score, routes = start_s, start_routes
    counters = {
        "tree_nodes": stats.nodes,
        "ils_rounds": stats.rounds,
        "moves_priced": stats.priced,
        "perturbations": dict(stats.kinds),
    }
    return _Found(start_s, score, routes, stats.rounds, stats.history, counters)


def _construct_search(
    data: PlanData,
    opts: MctsParams,
    rng: np.random.Generator,
    budget: Budget,
    start_s: float,
    start_routes: Routes,
) -> _Found:
    """ILS until it stagnates, then UCT over route construction (the ``construct`` design)."""
    run = _Search(data, opts, rng, budget)
    warm_s, warm_routes = run.warm_start(start_s, start_routes)
    run.explore()
    score, routes = run.tree.best_score, run.tree.best_routes
    if score < warm_s:
        score, routes = warm_s, warm_routes
    return _Found(warm_s, score, routes, run.iterations, run.history, run.counters())


class _Search:
    """The two phases' shared state: the tree, the ILS statistics, the best-so-far curve.

    ``budget`` is the search's share of the solve's budget (same start), so its elapsed
    seconds time the history.
    """

    def __init__(
        self, data: PlanData, opts: MctsParams, rng: np.random.Generator, budget: Budget
    ) -> None:
        self.data, self.opts, self.rng, self.budget = data, opts, rng, budget
        self.rounds = None if opts.max_iterations is None else opts.warm_iterations
        self.stats = IlsStats()
        self.history: list[tuple[float, float]] = []
        self.tree = TreeSearch(data, rng, opts)
        self.iterations = 0
        self.phases = 1

    def intensify(self, routes: Routes, first: bool) -> tuple[float, Routes] | None:
        """ILS from ``routes`` until it stagnates; None when its best is unbalanced
        (except on the ``first`` call, whose result is compared with its start)."""
        before = len(self.stats.history)
        score, ok, best = iterated_local_search(
            self.data,
            routes,
            self.rng,
            budget=self.budget,
            max_iterations=self.rounds,
            stats=self.stats,
            neighbours=self.tree.near,
            patience=self.opts.patience,
        )
        top = max((h[1] for h in self.history), default=-math.inf)
        self.history.extend(h for h in self.stats.history[before:] if h[1] > top + 1e-9)
        return (score, best) if ok or first else None

    def warm_start(self, start_s: float, start_routes: Routes) -> tuple[float, Routes]:
        """The first intensification from the incumbent (kept if that does not improve
        it in balance); the result seeds the tree."""
        warm = self.intensify(start_routes, True)
        assert warm is not None
        warm_s, warm_routes = warm
        violation = RouteState(self.data, warm_routes).violation()
        if warm_s < start_s or violation > SEARCH_BALANCE_EPS_MIN:
            warm_s, warm_routes = start_s, start_routes
        self.tree.seed(warm_routes, warm_s)
        return warm_s, warm_routes

    def explore(self) -> None:
        """Tree iterations until the budget or ``max_iterations``; a new best from a
        rollout sends the search back to intensification from it."""
        cap = self.opts.max_iterations
        tree = self.tree
        while self.data.n_parking > 1 and not self.budget.done():
            if cap is not None and self.iterations >= cap:
                break
            self.iterations += 1
            report_progress(iterations=self.iterations, phase="tree")
            if not tree.iterate(self.budget):
                continue
            self.history.append((self.budget.elapsed(), tree.best_score))
            report_progress(incumbent=tree.best_score)
            self.phases += 1
            better = self.intensify(tree.best_routes, False)
            if better is not None and better[0] > tree.best_score + 1e-9:
                tree.adopt(better[0], better[1])

    def counters(self) -> dict[str, int]:
        """The search's counts for ``info``."""
        return {
            "polished": self.tree.polished,
            "tree_nodes": self.tree.nodes,
            "ils_rounds": self.stats.rounds,
            "ils_phases": self.phases,
            "moves_priced": self.tree.priced + self.stats.priced,
        }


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
