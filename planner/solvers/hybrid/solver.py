"""The hybrid OR + RL planner: OR decides routes and stop schedules, RL flies the sorties.

1. OR stage: the best available search (``mcts``, else ``heuristic``, else ``greedy``;
   ``params['or_method']`` picks one) plans with the time left after loading the policy
   and the expected flying time (25-80 % of the limit; ``params['or_share']`` fixes the
   share). Its routes and its per-drone sortie queues are kept.
2. RL stage: at every stop the shared-PPO policy (``rl.load_policy()``, or
   ``params['policy']``: a path or a policy object) flies that stop's sorties in the RL
   environment, with the instance's obstacles and the truck's drones
   (:func:`rl.fly_stop`, assignment = the OR schedule's customer -> drone map).
   Each flown polyline becomes ``Sortie.path`` and its flown time ``Sortie.flight_min``.
3. Fallbacks: a sortie the policy fails (not reached, battery, over endurance, a path
   that breaks the spec's rules) flies the shortest path instead. Fallbacks are counted
   in ``info['fallbacks']`` and in the solution's ``extra``, never silently.
4. Balance: RL flights are longer than shortest paths, so the time balance is checked
   again; when flying broke it, detouring RL sorties of the longest route are replaced
   by shortest paths until it holds (``info['balance_fallbacks']``).

With ``params['rl_assign'] = True`` the policy also flies every stop choosing drones
itself; both variants are scored and the better one is returned
(``info['assignment']`` says which and by how much).
"""

from __future__ import annotations

import importlib
import importlib.util
import time
import warnings
from collections.abc import Mapping
from typing import Any

from planner.evaluation.evaluator import evaluate
from planner.model.instance import Instance
from planner.model.solution import Solution, Sortie
from planner.solvers.hybrid.flights import (
    balance_broken,
    check_flown,
    count_fallbacks,
    fallback_sortie,
    repair_balance,
)
from planner.solvers.result import SolveResult, make_result

#: OR methods tried in order; the first that is importable and runs is used.
OR_METHODS = ("mcts", "heuristic", "greedy")
#: Bounds on the OR stage's share of the time limit, and the expected seconds of flying
#: one sortie (measured with the shipped policy and the compiled environment on 2 CPU
#: cores: 0.001-0.0032 s, 2026-12-12; a 1.25-4x margin).
OR_SHARE_MIN, OR_SHARE_MAX = 0.25, 0.8
RL_SECONDS_PER_SORTIE = 0.004
_MODULES = {
    "mcts": "planner.solvers.mcts",
    "heuristic": "planner.solvers.heuristic",
    "greedy": "planner.solvers.greedy",
}


def solve_hybrid(
    instance: Instance,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | None = None,
) -> SolveResult:
    """Plan with OR, fly every sortie with the RL policy, fall back where it fails.

    Parameters
    ----------
    instance
        A validated instance.
    time_limit
        Seconds for the whole solve; see :func:`_or_budget` for the OR stage's part.
    seed
        Seeds the OR stage and the RL rollouts.
    params
        ``or_method``, ``or_share``, ``or_params`` (passed to the OR solver), ``policy``
        (path or policy object), ``rl_assign`` (bool) and ``rl_retries`` (sampled re-flights
        of a stop whose deterministic flight left customers unserved).

    Returns
    -------
    SolveResult
        Re-scored by the evaluator; ``info`` holds ``fallbacks``, ``rl_sorties``,
        ``fallback_reasons``, ``balance_broken_by_flying`` and the OR stage's outcome.
    """
    started = time.perf_counter()
    params = dict(params or {})
    info: dict[str, Any] = {}
    try:  # loaded first, so that torch's import counts against the budget
        rl = importlib.import_module("rl")
        policy = _policy(rl, params.get("policy"))
        _warm_up(rl, policy)
    except Exception as err:  # the plan is still returned, every sortie a counted fallback
        warnings.warn(f"hybrid: RL policy unavailable ({err}); all sorties fall back", stacklevel=2)
        rl, policy = None, None
        info["rl_error"] = f"{type(err).__name__}: {err}"
    info["rl_load_s"] = time.perf_counter() - started
    or_budget = _or_budget(instance, time_limit, info["rl_load_s"], rl is not None, params)
    or_result, or_errors = _or_stage(instance, or_budget, seed, params)
    info |= {
        "or_method": or_result.method,
        "or_budget_s": or_budget,
        "or_score": or_result.score,
        "or_feasible": or_result.evaluation.feasible,
        "or_runtime_s": or_result.runtime_s,
    }
    if or_errors:
        info["or_errors"] = or_errors
    rl_started = time.perf_counter()
    fly_kw: dict[str, Any] = (
        {"retries": int(params["rl_retries"])} if "rl_retries" in params else {}
    )
    # past the time limit each remaining stop is flown once (no sampled re-flights)
    fly_kw["deadline"] = started + time_limit
    variants = {"or": _fly(instance, or_result.solution, rl, policy, seed, True, fly_kw)}
    if params.get("rl_assign") and rl is not None:
        variants["rl"] = _fly(instance, or_result.solution, rl, policy, seed, False, fly_kw)
    scored = {k: (s, evaluate(instance, s)) for k, s in variants.items()}
    chosen = max(scored, key=lambda k: (scored[k][1].feasible, scored[k][1].score, k == "or"))
    if len(scored) > 1:
        info["assignment"] = {
            "chosen": chosen,
            **{f"{k}_score": ev.score for k, (_, ev) in scored.items()},
            **{f"{k}_feasible": ev.feasible for k, (_, ev) in scored.items()},
        }
    solution, evaluation = scored[chosen]

    broke = balance_broken(evaluation) and not balance_broken(or_result.evaluation)
    repaired = 0
    if broke:
        solution, evaluation, repaired = repair_balance(instance, solution, evaluation)
    info["rl_runtime_s"] = time.perf_counter() - rl_started
    info["balance_broken_by_flying"] = broke
    info["balance_repaired"] = broke and not balance_broken(evaluation)
    info["balance_fallbacks"] = repaired
    info.update(_flight_stats(instance, solution))
    solution = Solution(
        solution.instance,
        "hybrid",
        solution.routes,
        solution.sorties,
        {"hybrid": {k: v for k, v in info.items() if k != "or_errors"}},
    )
    return make_result(
        instance,
        solution,
        method="hybrid",
        seed=seed,
        started=started,
        bound=or_result.bound,  # RL flights are never shorter, so an OR bound stays valid
        iterations=or_result.iterations,
        info=info,
    )


def _or_budget(
    instance: Instance, time_limit: float, spent: float, flying: bool, params: Mapping[str, Any]
) -> float:
    """Seconds for the OR stage: ``or_share`` of the limit when given, else what is left
    after the expected flying time, between 25 % and 80 % of the limit."""
    if "or_share" in params:
        return max(time_limit * float(params["or_share"]), 1e-3)
    flights = len(instance.customers) * (2 if params.get("rl_assign") else 1)
    expected = RL_SECONDS_PER_SORTIE * flights if flying else 0.0
    left = time_limit - spent - expected
    return max(min(left, OR_SHARE_MAX * time_limit), OR_SHARE_MIN * time_limit, 1e-3)


def _or_stage(
    instance: Instance, time_limit: float, seed: int, params: Mapping[str, Any]
) -> tuple[SolveResult, list[str]]:
    """The first OR method that is available and runs; errors of the others are kept."""
    methods = [params["or_method"]] if params.get("or_method") else list(OR_METHODS)
    errors: list[str] = []
    for method in methods:
        module = _MODULES.get(method)
        if module is not None and importlib.util.find_spec(module) is None:
            errors.append(f"{method}: not available")
            continue
        try:
            from planner.solvers import SOLVERS

            result = SOLVERS[method](
                instance, time_limit=time_limit, seed=seed, params=dict(params.get("or_params", {}))
            )
            return result, errors
        except Exception as err:
            errors.append(f"{method}: {type(err).__name__}: {err}")
    from planner.solvers.greedy import solve_greedy

    return solve_greedy(instance, time_limit=time_limit, seed=seed), errors


def _warm_up(rl: Any, policy: Any) -> None:
    """Have numba compile the environment now: the time then counts as loading."""
    warm = getattr(rl, "warm_up", None)
    if warm is not None:
        warm(getattr(policy, "options", None))


def _policy(rl: Any, spec: Any) -> Any:
    """A policy object: given one, the one at a path, or the shipped default."""
    if spec is not None and hasattr(spec, "act"):
        return spec
    return rl.load_policy(None if spec is None else str(spec))


def _fly(
    instance: Instance,
    plan: Solution,
    rl: Any,
    policy: Any,
    seed: int,
    use_or_assignment: bool,
    fly_kw: Mapping[str, Any],
) -> Solution:
    """The plan with each stop's sorties flown by the policy (fallbacks where it fails)."""
    sorties: list[Sortie] = []
    stop_no = 0
    for route in plan.routes:
        truck = instance.trucks[instance.truck_index[route.truck]]
        for pid in route.stops:
            queue = [s for s in plan.sorties if s.truck == truck.id and s.parking_point == pid]
            if not queue:
                continue
            assignment = {s.customer: s.drone for s in queue}
            flown: dict[str, Any] = {}
            order: list[str] = [s.customer for s in queue]
            failure = "rl_unavailable"
            if rl is not None:
                try:
                    results = rl.fly_stop(
                        policy,
                        instance,
                        pid,
                        truck.drones,
                        [s.customer for s in queue],
                        assignment=assignment if use_or_assignment else None,
                        seed=seed * 10_007 + stop_no,
                        **_stop_kw(fly_kw),
                    )
                    flown = {str(f.customer): f for f in results}
                    if not use_or_assignment:
                        order = [str(f.customer) for f in sorted(results, key=_launch)]
                        order += [c for c in [s.customer for s in queue] if c not in flown]
                except Exception as err:
                    failure = f"rl_error: {type(err).__name__}: {err}"
            stop_no += 1
            for cid in order:
                f = flown.get(cid)
                drone = assignment[cid]
                if f is not None and not use_or_assignment:
                    drone = int(getattr(f, "drone", drone))
                if f is None:
                    sorties.append(fallback_sortie(instance, truck.id, drone, pid, cid, failure))
                    continue
                check = check_flown(instance, truck.id, drone, pid, f)
                if check.reason:
                    sorties.append(
                        fallback_sortie(instance, truck.id, drone, pid, cid, check.reason)
                    )
                else:
                    sorties.append(
                        Sortie(
                            truck.id, drone, pid, cid, check.flight_min, check.path, {"rl": True}
                        )
                    )
    return Solution(plan.instance, "hybrid", plan.routes, tuple(sorties))


def _stop_kw(fly_kw: Mapping[str, Any]) -> dict[str, Any]:
    """Keyword arguments of one ``fly_stop`` call: no re-flights once past the deadline."""
    kw = {k: v for k, v in fly_kw.items() if k != "deadline"}
    if time.perf_counter() > fly_kw.get("deadline", float("inf")):
        kw["retries"] = 0
    return kw


def _launch(flown: Any) -> float:
    """When the policy launched a flight (flights it never launched sort last)."""
    start = getattr(flown, "start_min", None)
    return float(start) if start is not None and start == start else float("inf")


def _flight_stats(instance: Instance, solution: Solution) -> dict[str, Any]:
    """Counts of RL and fallback sorties and RL vs shortest-path flight minutes."""
    reasons = count_fallbacks(solution.sorties)
    rl_sorties = [s for s in solution.sorties if s.extra.get("rl")]
    rl_min = sum(s.flight_min or 0.0 for s in rl_sorties)
    short_min = sum(instance.shortest_flight_min(s.parking_point, s.customer) for s in rl_sorties)
    return {
        "rl_sorties": len(rl_sorties),
        "fallbacks": sum(reasons.values()),
        "fallback_reasons": reasons,
        "rl_flight_min": rl_min,
        "rl_shortest_flight_min": short_min,
        "rl_extra_flight_pct": 100.0 * (rl_min - short_min) / short_min if short_min else 0.0,
    }
