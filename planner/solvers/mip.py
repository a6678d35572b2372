"""The exact planner (``-m mip``): the whole model of the spec in OR-Tools CP-SAT.

Per truck a circuit with optional parking-point nodes chooses its route, every parking
point joins exactly one circuit, each visited stop picks one schedule from its exact
candidate set (:func:`planner.scheduling.candidate_schedules`), arrival times follow
the arcs with equality (trucks never wait), each customer's reward decays linearly and
is clipped at 0 with a max constraint, and the time balance is linearised. Times are
integer ticks of ``1 / scale`` minutes; the integer model is a relaxation whose error
``eps`` on every plan's score is bounded, and the near-optimal plans are re-timed in
floating point so the returned plan is the true optimum (``docs/mip.md``).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from ortools.sat.python import cp_model

from planner.bound import relaxation_bound
from planner.instance import Instance
from planner.plan import PlanData, build_solution
from planner.result import SolveResult, make_result
from planner.solvers.greedy import solve_greedy
from planner.solvers.mip_model import Candidates, MipModel, Plan, build_candidates, plan_score

#: Default CP-SAT workers: the project's machines have two cores.
WORKERS = 2
#: Most near-optimal plans re-timed in floating point by the polish step.
POLISH_CAP = 200


def solve_mip(
    instance: Instance,
    *,
    time_limit: float = 60.0,
    seed: int = 0,
    params: Mapping[str, Any] | None = None,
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
        ``workers`` (default 2), ``scale`` (ticks per minute, default automatic),
        ``hint`` (default True), ``polish_cap`` (default 200), ``log`` (False),
        ``same_duration`` (candidate mode, default automatic; False is inexact
        under a binding balance and for tests only).

    Returns
    -------
    SolveResult
        Status OPTIMAL when proven, FEASIBLE with ``bound`` otherwise, INFEASIBLE when
        the time balance cannot be met by any plan.
    """
    started = time.perf_counter()
    opts = dict(params or {})
    data = instance.planning
    greedy = solve_greedy(instance, time_limit=max(0.05, 0.05 * time_limit), seed=seed)
    cands = build_candidates(data, same_duration=opts.get("same_duration"))
    relax = relaxation_bound(data, cands)
    model = MipModel(data, cands, scale=opts.get("scale"))
    hint_plan = _greedy_plan(data, cands, greedy)
    if opts.get("hint", True) and hint_plan is not None:
        model.hint(hint_plan)

    def left() -> float:
        return time_limit - (time.perf_counter() - started)

    best: tuple[float, Plan] | None = None
    if hint_plan is not None and greedy.evaluation.feasible:
        best = (plan_score(data, cands, hint_plan)[0], hint_plan)
    proven = infeasible = False
    cp_bound: float | None = None
    info: dict[str, Any] = {"scale": model.scale, "obj_scale": model.k, "eps": model.eps}
    info["exact_candidates"] = cands.exact
    info["candidates"] = sum(len(c) for c in cands.by_stop.values())
    for _round in range(5):
        if left() <= 0.05:
            break
        solver = _solver(left(), seed, int(opts.get("workers", WORKERS)), bool(opts.get("log")))
        status = solver.solve(model.model)
        info["cp_status"] = solver.status_name(status)
        if status == cp_model.INFEASIBLE:
            infeasible = best is None and cands.exact
            proven = best is not None and cands.exact
            break
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            break
        j_star = round(solver.objective_value)
        cp_bound = model.score_of(solver.best_objective_bound) + model.eps
        found = [model.extract(solver)]
        if status == cp_model.OPTIMAL and left() > 0.05:
            found += model.enumerate_window(j_star, left(), int(opts.get("polish_cap", POLISH_CAP)))
        scored = [(plan_score(data, cands, p), p) for p in found]
        feasible = [(s, p) for (s, ok), p in scored if ok]
        for s, p in feasible:
            if best is None or (s, _key(p)) > (best[0], _key(best[1])):
                best = (s, p)
        if status != cp_model.OPTIMAL:
            break
        if best is not None and best[0] >= model.score_of(j_star) - model.eps - 1e-12:
            proven = cands.exact and not model.window_capped
            break
        model.forbid([p for (_, ok), p in scored if not ok])  # float-infeasible: exclude
    bound = relax if cp_bound is None or not cands.exact else min(relax, cp_bound)
    if proven and best is not None:
        bound = best[0]
    info["cp_bound"] = cp_bound
    info["relaxation_bound"] = relax
    if best is None:
        return make_result(
            instance,
            greedy.solution,
            method="mip",
            seed=seed,
            started=started,
            proven_infeasible=infeasible,
            bound=None if infeasible else bound,
            info=info,
        )
    score, plan = best
    solution = build_solution(data, plan.routes, method="mip", schedules=plan.queues(cands))
    return make_result(
        instance,
        solution,
        method="mip",
        seed=seed,
        started=started,
        claimed_score=score,
        proven_optimal=proven,
        bound=bound,
        info=info,
    )


def _key(plan: Plan) -> tuple[Any, ...]:
    """Deterministic tie-break between plans of equal score (smaller routes first)."""
    return tuple(tuple(-p for p in r) for r in plan.routes)


def _solver(limit: float, seed: int, workers: int, log: bool) -> cp_model.CpSolver:
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = max(0.01, limit)
    solver.parameters.random_seed = seed
    solver.parameters.num_workers = workers
    solver.parameters.log_search_progress = log
    return solver


def _greedy_plan(data: PlanData, cands: Candidates, greedy: SolveResult) -> Plan | None:
    """The greedy plan as routes and candidate indices (its LPT schedules are candidates)."""
    inst = data.instance
    routes: list[list[int]] = [[] for _ in inst.trucks]
    for r in greedy.solution.routes:
        routes[inst.truck_index[r.truck]] = [inst.parking_index[p] for p in r.stops]
    choice: dict[tuple[int, int], int] = {}
    for v, route in enumerate(routes):
        for p in route:
            idx = cands.default_index.get((int(data.drones[v]), p))
            if idx is None:
                return None
            choice[(v, p)] = idx
    return Plan(tuple(tuple(r) for r in routes), choice)
