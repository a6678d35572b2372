"""The exact planner (``-m mip``): the whole model of the spec in OR-Tools CP-SAT.

Per truck a circuit with optional parking-point nodes chooses its route, every parking
point joins exactly one circuit, each visited stop picks one schedule from its exact
candidate set (:func:`planner.planning.scheduling.candidate_schedules`), arrival times follow
the arcs with equality (trucks never wait), each customer's reward decays linearly and
is clipped at 0 with a max constraint, and the time balance is linearised. Times are
integer ticks of ``1 / scale`` minutes; the integer model is a relaxation whose error
``eps`` on every plan's score is bounded, and the near-optimal plans are re-timed in
floating point so the returned plan is the true optimum (``docs/mip.md``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ortools.sat.python import cp_model

from planner.model.instance import Instance
from planner.planning.plan_data import PlanData, build_solution, plan_data
from planner.planning.scheduling import Queues
from planner.solvers.budget import Budget
from planner.solvers.greedy import GreedyParams, solve_greedy
from planner.solvers.mip.bound import relaxation_bound
from planner.solvers.mip.candidates import (
    Candidates,
    CandidatesUnfinished,
    Plan,
    build_candidates,
    greedy_plan,
    plan_in,
    plan_score,
)
from planner.solvers.mip.cpsat import make_solver, solve_stoppable
from planner.solvers.mip.cuts import add_cap
from planner.solvers.mip.model import MipModel
from planner.solvers.mip.params import MipParams
from planner.solvers.mip.splits import is_linear, search_splits
from planner.solvers.mip.subsets import SubsetBound, slack, subset_bound
from planner.solvers.params import parse_params
from planner.solvers.progress import report as report_progress
from planner.solvers.result import SolveResult, make_result

#: Seconds below which no further CP-SAT solve is started.
MIN_SOLVE_S = 0.05


def solve_mip(
    instance: Instance,
    *,
    time_limit: float = 60.0,
    seed: int = 0,
    params: Mapping[str, Any] | MipParams | None = None,
) -> SolveResult:
    """Solve ``instance`` exactly (or anytime, within ``time_limit`` seconds).

    Parameters
    ----------
    instance
        A validated instance.
    time_limit
        Wall-clock seconds for the whole solve, greedy warm start included.
    seed
        CP-SAT's ``random_seed``.
    params
        A mapping of :class:`MipParams` fields, or a :class:`MipParams`.

    Returns
    -------
    SolveResult
        Status OPTIMAL when proven, FEASIBLE with ``bound`` otherwise, INFEASIBLE when
        the time balance cannot be met by any plan.
    """
    opts = parse_params(MipParams, params, "mip")
    budget = Budget(time_limit)
    data = plan_data(instance)
    greedy = solve_greedy(
        instance, time_limit=max(0.05, 0.05 * time_limit), seed=seed, params=GreedyParams()
    )
    run = _Run(data, seed, opts, budget)
    info: dict[str, Any] = {}
    relax = run.solve_phases(greedy, info)
    bound: float | None = min(b for b in (relax, run.cp_bound, run.dp_bound) if b is not None)
    if bound is not None and not math.isfinite(bound):
        bound = None
    if run.proven and run.best is not None:
        bound = run.best[0]
    info["cp_bound"] = run.cp_bound
    info["relaxation_bound"] = relax
    info["subset_bound"] = run.dp_bound
    common: dict[str, Any] = {"method": "mip", "seed": seed, "started": budget, "info": info}
    if run.best is None:
        return make_result(
            instance,
            greedy.solution,
            proven_infeasible=run.infeasible,
            bound=None if run.infeasible else bound,
            **common,
        )
    score, routes, queues = run.best
    solution = build_solution(data, routes, method="mip", schedules=queues)
    return make_result(
        instance, solution, claimed_score=score, proven_optimal=run.proven, bound=bound, **common
    )


Best = tuple[float, tuple[tuple[int, ...], ...], dict[tuple[int, int], Queues]]


class _Run:
    """State across phases: the best float-feasible plan, bounds, proofs."""

    def __init__(self, data: PlanData, seed: int, opts: MipParams, budget: Budget) -> None:
        self.data, self.seed, self.opts, self.budget = data, seed, opts, budget
        self.best: Best | None = None
        self.cp_bound: float | None = None
        self.dp_bound: float | None = None
        self.subsets: SubsetBound | None = None
        self.proven = self.infeasible = False
        self.upper: tuple[float, float] | None = None  # (scaled objective cap, its scale)

    def solve_phases(self, greedy: SolveResult, info: dict[str, Any]) -> float:
        """Run the phases until one is final; returns the relaxation bound.

        Phase "pareto": Pareto schedules; under a time balance with padding as relaxation.
        Phase "full": one schedule per distinct duration, needed only when phase 1's
        optimum leans on padding (a longer stop) to meet the balance.
        """
        data, forced = self.data, self.opts.same_duration
        balanced = data.instance.balance_tolerance is not None and data.n_trucks >= 2
        phases = [forced] if forced is not None else ([False, True] if balanced else [False])
        try:
            cands = build_candidates(data, same_duration=phases[0], budget=self.budget)
        except CandidatesUnfinished:  # out of time: the greedy plan, no bound
            info["candidates"] = "unfinished at the time limit"
            return math.inf
        relax = relaxation_bound(data, cands)
        self.offer_greedy(cands, greedy)
        if self.opts.subsets and self.run_subsets(cands, info):
            return relax
        for i, same in enumerate(phases):
            if i:
                try:
                    cands = build_candidates(data, same_duration=same, budget=self.budget)
                except CandidatesUnfinished:
                    break
            padding = balanced and not same and forced is None
            model = MipModel(data, cands, scale=self.opts.scale, padding=padding)
            info.update(scale=model.scale, obj_scale=model.k, eps=model.eps)
            info.update(exact_candidates=cands.exact, phase=i + 1, padding=padding)
            info["candidates"] = sum(len(c) for c in cands.by_stop.values())
            exact = cands.exact and (same or not balanced or padding)
            t_phase = self.budget.elapsed()
            done = self.phase(model, cands, exact, info)
            info.setdefault("phase_s", []).append(round(self.budget.elapsed() - t_phase, 3))
            if done or self.budget.left() <= MIN_SOLVE_S:
                break
        return relax

    def run_subsets(self, cands: Candidates, info: dict[str, Any]) -> bool:
        """The subset DP (:mod:`~.subsets`); True when it proved the optimum."""
        t0 = self.budget.elapsed()
        sub = subset_bound(self.data, cands, self.budget)
        if sub is None:
            return False
        self.subsets = sub
        self.dp_bound = sub.bound + slack(sub.bound)
        report_progress(bound=self.dp_bound)
        if sub.plan is not None:
            self.offer(cands, sub.plan)
        self.proven = self.best is not None and self.best[0] >= sub.bound - slack(sub.bound)
        info["subsets"] = {
            "labels": sub.labels,
            "bound": sub.bound,
            "proved": bool(self.proven),
            "seconds": round(self.budget.elapsed() - t0, 3),
        }
        if self.opts.splits and not self.proven and self.data.n_trucks == 2:
            self.proven = self.search_splits(sub, info)
        return self.proven or self.infeasible

    def search_splits(self, sub: SubsetBound, info: dict[str, Any]) -> bool:
        """The exact split search (:mod:`~.splits`) on half the time left; True if proved.

        Sets ``infeasible`` when it proves that no plan meets the balance.
        """
        t0 = self.budget.elapsed()
        try:
            cands = build_candidates(self.data, same_duration=True, budget=self.budget)
        except CandidatesUnfinished:
            return False
        if not cands.exact or not is_linear(self.data, cands):
            return False
        budget = self.budget.sub(0.5 * self.budget.left())
        incumbent = None if self.best is None else self.best[0]
        finished, plan = search_splits(self.data, cands, sub, incumbent, budget)
        proved = finished and (plan is not None or incumbent is not None)
        if plan is not None:
            proved = proved and bool(plan_score(self.data, cands, plan)[1])
            self.offer(cands, plan)
        self.infeasible = finished and plan is None and incumbent is None
        info["splits"] = {
            "finished": finished,
            "proved": proved or self.infeasible,
            "seconds": round(self.budget.elapsed() - t0, 3),
        }
        return proved

    def offer(self, cands: Candidates, plan: Plan) -> None:
        score, ok = plan_score(self.data, cands, plan)
        if not ok:
            return
        key = (score, _key(plan.routes))
        if self.best is None or key > (self.best[0], _key(self.best[1])):
            self.best = (score, plan.routes, plan.queues(cands))
            report_progress(incumbent=score)

    def offer_greedy(self, cands: Candidates, greedy: SolveResult) -> None:
        plan = greedy_plan(self.data, cands, greedy.solution)
        if plan is not None and greedy.evaluation.feasible:
            self.offer(cands, plan)

    def hint_plan(self, cands: Candidates) -> Plan | None:
        """The best plan so far in ``cands``' indices (schedules matched by timing)."""
        if self.best is None:
            return None
        return plan_in(self.data, cands, self.best[1], self.best[2])

    def phase(self, model: MipModel, cands: Candidates, exact: bool, info: dict[str, Any]) -> bool:
        """Solve one model; True when the result is final (proven, infeasible or out of time)."""
        hint = self.hint_plan(cands)
        if self.opts.hint and hint is not None:
            model.hint(hint)
        if self.subsets is not None:
            add_cap(model, self.subsets)
        if self.upper is not None and self.upper[1] == model.k * model.scale:
            # phase 1's bound, widened by the rounding error of both models
            width = math.ceil(2 * model.eps * model.k * model.scale) + 1
            model.model.add(model.objective <= math.ceil(self.upper[0]) + width)
        for _round in range(5):
            if self.budget.left() <= MIN_SOLVE_S:
                return True
            solver = make_solver(self.budget.left(), self.seed, self.opts.workers, self.opts.log)
            outcome = solve_stoppable(solver, model)
            status = outcome.status
            info["cp_status"] = outcome.status_name
            if outcome.killed:  # CP-SAT overran its limit and was stopped by force
                info["cp_killed"] = info.get("cp_killed", 0) + 1
            if status == cp_model.INFEASIBLE:
                # model is a relaxation of the remaining plans: nothing better exists
                self.infeasible = self.best is None and exact
                self.proven = self.best is not None and exact
                return True
            if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
                return True
            j_star = round(outcome.objective_value)
            if exact:  # the model is a relaxation of the problem: its bound is valid
                b = model.score_of(outcome.best_objective_bound) + model.eps
                self.cp_bound = b if self.cp_bound is None else min(self.cp_bound, b)
                report_progress(bound=self.cp_bound)
            found = [model.extract(outcome)]
            if status == cp_model.OPTIMAL and self.budget.left() > MIN_SOLVE_S:
                found += model.enumerate_window(j_star, self.budget.left(), self.opts.polish_cap)
            for plan in found:
                self.offer(cands, plan)
            if status != cp_model.OPTIMAL:
                return True
            target = model.score_of(j_star) - model.eps - 1e-12
            if self.best is not None and self.best[0] >= target:
                self.proven = exact and not model.window_capped
                return True
            if model.padding:  # the optimum needs a longer stop: go to the full model
                self.upper = (float(outcome.best_objective_bound), model.k * model.scale)
                return False
            model.forbid([p for p in found if not plan_score(self.data, cands, p)[1]])
        return False


def _key(routes: tuple[tuple[int, ...], ...]) -> tuple[Any, ...]:
    """Deterministic tie-break between plans of equal score (smaller routes first)."""
    return tuple(tuple(-p for p in r) for r in routes)


def score_upper_bound(instance: Instance, time_limit: float = 10.0, seed: int = 0) -> float:
    """The tighter of :func:`~.bound.relaxation_bound` and the MIP's proven bound.

    Parameters
    ----------
    instance
        A validated instance.
    time_limit
        Seconds for the MIP; ``0`` gives the relaxation bound alone.
    """
    budget = Budget(time_limit)
    data = plan_data(instance)
    cands = build_candidates(data)
    bound = relaxation_bound(data, cands)
    left = budget.left()
    if left > 0.1:
        result = solve_mip(instance, time_limit=left, seed=seed, params=MipParams())
        if result.bound is not None:
            bound = min(bound, result.bound)
    return bound
