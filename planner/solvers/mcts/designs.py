"""The two searches of ``-m mcts`` from the first incumbent: UCT over the ILS's
perturbations (``perturb``) and ILS-then-UCT over route construction (``construct``); see
:mod:`planner.solvers.mcts`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData
from planner.routing.perturb_tree import PerturbTree, WalkClock, WalkStats, tree_guided_ils
from planner.routing.search import neighbour_lists
from planner.routing.state import RouteState
from planner.routing.tree import TreeSearch
from planner.solvers.budget import Budget
from planner.solvers.heuristic import ACCEPT_FRACTION, NEIGHBOURS, IlsStats, iterated_local_search
from planner.solvers.mcts.params import MctsParams
from planner.solvers.progress import report as report_progress

Routes = list[list[int]]


@dataclass
class Found:
    """What a design's search found: its warm start's and best score and routes, its
    iteration count, best-so-far curve and counters for ``info``."""

    warm_score: float
    score: float
    routes: Routes
    iterations: int
    history: list[tuple[float, float]]
    counters: dict[str, Any]


def perturb_search(
    data: PlanData,
    opts: MctsParams,
    rng: np.random.Generator,
    budget: Budget,
    start_s: float,
    start_routes: Routes,
) -> Found:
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
    return Found(start_s, score, routes, stats.rounds, stats.history, counters)


def construct_search(
    data: PlanData,
    opts: MctsParams,
    rng: np.random.Generator,
    budget: Budget,
    start_s: float,
    start_routes: Routes,
) -> Found:
    """ILS until it stagnates, then UCT over route construction (the ``construct`` design)."""
    run = _Search(data, opts, rng, budget)
    warm_s, warm_routes = run.warm_start(start_s, start_routes)
    run.explore()
    score, routes = run.tree.best_score, run.tree.best_routes
    if score < warm_s:
        score, routes = warm_s, warm_routes
    return Found(warm_s, score, routes, run.iterations, run.history, run.counters())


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
