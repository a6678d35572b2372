"""The hybrid OR + RL planner: OR decides routes and stop schedules, RL flies the sorties.

1. OR stage: the best available search (``mcts``, else ``heuristic``, else ``greedy``;
   ``or_method`` picks one) plans with the time left after loading the policy and the
   expected flying time (25-80 % of the limit; ``or_share`` fixes the share). Its routes
   and its per-drone sortie queues are kept.
2. RL stage: at every stop a :class:`~planner.solvers.hybrid.protocol.StopFlyer` (the
   shipped shared-PPO policy by default, see :func:`rl.bridge.flyer.load_flyer`) flies
   that stop's sorties in the RL environment, with the instance's obstacles and the
   truck's drones (assignment = the OR schedule's customer -> drone map). Each flown
   polyline becomes ``Sortie.path`` and its flown time ``Sortie.flight_min``.
3. Fallbacks: a sortie the policy fails (not reached, battery, over endurance, a path
   that breaks the spec's rules) flies the shortest path instead. Fallbacks are counted
   in ``info['fallbacks']`` and in the solution's ``extra``, never silently.
4. Balance: RL flights are longer than shortest paths, so the time balance is checked
   again; when flying broke it, detouring RL sorties of the longest route are replaced
   by shortest paths until it holds (``info['balance_fallbacks']``).

With ``rl_assign=True`` the policy also flies every stop choosing drones itself; both
variants are scored and the better one is returned (``info['assignment']`` says which
and by how much).

:mod:`rl` is reached only through :mod:`rl.bridge`, imported on first use so that the
planner works (every sortie a counted fallback) where rl or torch is not installed.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from planner.evaluation.evaluator import Evaluation, evaluate
from planner.model.instance import Instance
from planner.model.solution import Solution
from planner.solvers import SOLVERS, solve, solver_available
from planner.solvers.budget import Budget
from planner.solvers.greedy import solve_greedy
from planner.solvers.hybrid.flights import balance_broken, repair_balance
from planner.solvers.hybrid.flying import flight_stats, fly_plan
from planner.solvers.hybrid.protocol import StopFlyer
from planner.solvers.params import ParamError, at_least, parse_params
from planner.solvers.result import SolveResult, make_result

#: OR methods tried in order; the first that is importable and runs is used.
OR_METHODS = ("mcts", "heuristic", "greedy")
#: Bounds on the OR stage's share of the time limit, the expected seconds of flying one
#: sortie and the seconds kept for scoring the flown plan (and repairing its balance).
#: Measured with the continuous mixed policy's numpy actor on 2 CPU cores shared with other
#: jobs (load 6), 2026-12-15: 0.0015 s per sortie on paper-l, 0.0049 s on paper-m; with
#: 0.004 s and no scoring reserve paper-m at ``--time-limit 10 --plot`` lost 5-15 sorties
#: to the time limit.
OR_SHARE_MIN, OR_SHARE_MAX = 0.25, 0.8
RL_SECONDS_PER_SORTIE = 0.006
RL_SCORING_S = 0.3


@dataclass(frozen=True)
class HybridParams:
    """The hybrid's knobs (``params=`` of :func:`solve_hybrid`, ``--param KEY=VALUE``).

    Attributes
    ----------
    or_method
        The OR solver to plan with (any registered method but ``hybrid``); None tries
        :data:`OR_METHODS` in order.
    or_share
        Fixed share of the time limit for the OR stage, in (0, 1]; None sizes it to what
        flying is expected to leave.
    or_params
        Passed to the OR solver as its ``params``.
    policy
        Who flies: None for the shipped policy, a path to a trained one, a policy object
        (what :func:`rl.bridge.flyer.load_flyer` accepts), or a ready
        :class:`~planner.solvers.hybrid.protocol.StopFlyer`. Typed ``object`` because the
        planner cannot name rl's policy type; rl.bridge checks it when loading.
    rl_assign
        Also let the policy choose the drones, and keep the better of the two plans.
    rl_retries
        Sampled re-flights of a stop whose first flight left customers unserved (none
        once the time limit has passed).
    """

    or_method: str | None = None
    or_share: float | None = None
    or_params: Mapping[str, Any] = field(default_factory=dict)
    policy: object = None
    rl_assign: bool = False
    rl_retries: int = 3

    def __post_init__(self) -> None:
        if self.or_method is not None and (
            self.or_method == "hybrid" or self.or_method not in SOLVERS
        ):
            others = ", ".join(sorted(m for m in SOLVERS if m != "hybrid"))
            raise ParamError("or_method", f"must be one of {others}, got {self.or_method!r}")
        if self.or_share is not None and not 0.0 < self.or_share <= 1.0:
            raise ParamError("or_share", f"must lie in (0, 1], got {self.or_share}")
        at_least("rl_retries", self.rl_retries, 0)


def solve_hybrid(
    instance: Instance,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | HybridParams | None = None,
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
        A :class:`HybridParams` or a mapping of its fields.

    Returns
    -------
    SolveResult
        Re-scored by the evaluator; ``info`` holds ``fallbacks``, ``rl_sorties``,
        ``fallback_reasons``, ``balance_broken_by_flying`` and the OR stage's outcome.

    Raises
    ------
    planner.model.errors.InputError
        For an unknown parameter or a bad value (naming it).
    """
    hp = parse_params(HybridParams, params, "hybrid")
    budget = Budget(time_limit)
    info: dict[str, Any] = {}
    flyer = _load_flyer(hp.policy, info)  # first, so that torch's import counts
    info["rl_load_s"] = budget.elapsed()
    or_budget = _or_budget(instance, time_limit, info["rl_load_s"], flyer is not None, hp)
    or_result, or_errors = _or_stage(instance, or_budget, seed, hp)
    info |= _or_info(or_result, or_budget, or_errors)
    rl_started = time.perf_counter()
    solution, evaluation = _fly_variants(
        instance, or_result.solution, flyer, seed, hp, budget, info
    )
    solution = _keep_balance(instance, solution, evaluation, or_result.evaluation, info)
    info["rl_runtime_s"] = time.perf_counter() - rl_started
    info.update(flight_stats(instance, solution))
    # Wall-clock figures (keys ending in _s) stay in info, for the printed summary: the
    # file must be byte-identical for the same seed.
    extra = {"hybrid": {k: v for k, v in info.items() if k != "or_errors" and not k.endswith("_s")}}
    solution = Solution(solution.instance, "hybrid", solution.routes, solution.sorties, extra)
    return make_result(
        instance,
        solution,
        method="hybrid",
        seed=seed,
        started=budget.start,
        bound=or_result.bound,  # RL flights are never shorter, so an OR bound stays valid
        iterations=or_result.iterations,
        info=info,
    )


def _or_info(result: SolveResult, budget_s: float, errors: list[str]) -> dict[str, Any]:
    """What the OR stage did, for ``info`` (``or_errors`` only when some method failed)."""
    info: dict[str, Any] = {
        "or_method": result.method,
        "or_budget_s": budget_s,
        "or_score": result.score,
        "or_feasible": result.evaluation.feasible,
        "or_runtime_s": result.runtime_s,
    }
    if errors:
        info["or_errors"] = errors
    return info


def _keep_balance(
    instance: Instance,
    solution: Solution,
    evaluation: Evaluation,
    or_evaluation: Evaluation,
    info: dict[str, Any],
) -> Solution:
    """``solution`` with the balance repaired when flying broke it (not when OR did)."""
    broke = balance_broken(evaluation) and not balance_broken(or_evaluation)
    repaired = 0
    if broke:
        solution, evaluation, repaired = repair_balance(instance, solution, evaluation)
    info["balance_broken_by_flying"] = broke
    info["balance_repaired"] = broke and not balance_broken(evaluation)
    info["balance_fallbacks"] = repaired
    return solution


def _load_flyer(spec: object, info: dict[str, Any]) -> StopFlyer | None:
    """The flyer for ``spec``, warmed up; None (and ``info['rl_error']``) when it fails.

    A failure is a warning, not an error: the plan is still returned, every sortie a
    counted fallback.
    """
    try:
        if isinstance(spec, StopFlyer):
            flyer: StopFlyer = spec
        else:
            from rl.bridge.flyer import load_flyer

            flyer = load_flyer(spec)
        flyer.warm_up()  # numba compiles now, so the time counts as loading
    except Exception as err:
        warnings.warn(f"hybrid: RL policy unavailable ({err}); all sorties fall back", stacklevel=3)
        info["rl_error"] = f"{type(err).__name__}: {err}"
        return None
    return flyer


def _or_budget(
    instance: Instance, time_limit: float, spent: float, flying: bool, hp: HybridParams
) -> float:
    """Seconds for the OR stage: ``or_share`` of the limit when given, else what is left
    after the expected flying time, between 25 % and 80 % of the limit."""
    if hp.or_share is not None:
        return max(time_limit * hp.or_share, 1e-3)
    flights = len(instance.customers) * (2 if hp.rl_assign else 1)
    expected = RL_SECONDS_PER_SORTIE * flights + RL_SCORING_S if flying else 0.0
    left = time_limit - spent - expected
    return max(min(left, OR_SHARE_MAX * time_limit), OR_SHARE_MIN * time_limit, 1e-3)


def _or_stage(
    instance: Instance, time_limit: float, seed: int, hp: HybridParams
) -> tuple[SolveResult, list[str]]:
    """The first OR method that is available and runs; errors of the others are kept."""
    methods = [hp.or_method] if hp.or_method else list(OR_METHODS)
    errors: list[str] = []
    for method in methods:
        if not solver_available(method):
            errors.append(f"{method}: not available")
            continue
        try:
            # through solve(), which checks or_params and counts the module's import
            result = solve(instance, method, time_limit=time_limit, seed=seed, params=hp.or_params)
            return result, errors
        except Exception as err:
            errors.append(f"{method}: {type(err).__name__}: {err}")
    return solve_greedy(instance, time_limit=time_limit, seed=seed), errors


def _fly_variants(
    instance: Instance,
    plan: Solution,
    flyer: StopFlyer | None,
    seed: int,
    hp: HybridParams,
    budget: Budget,
    info: dict[str, Any],
) -> tuple[Solution, Evaluation]:
    """The plan flown with the OR drone assignment and, with ``rl_assign``, with the
    policy's own; the better of the two (OR's on a tie), scored by the evaluator."""
    variants = {"or": fly_plan(instance, plan, flyer, seed, True, hp.rl_retries, budget)}
    if hp.rl_assign and flyer is not None:
        variants["rl"] = fly_plan(instance, plan, flyer, seed, False, hp.rl_retries, budget)
    scored = {k: (s, evaluate(instance, s)) for k, s in variants.items()}
    chosen = max(scored, key=lambda k: (scored[k][1].feasible, scored[k][1].score, k == "or"))
    if len(scored) > 1:
        info["assignment"] = {
            "chosen": chosen,
            **{f"{k}_score": ev.score for k, (_, ev) in scored.items()},
            **{f"{k}_feasible": ev.feasible for k, (_, ev) in scored.items()},
        }
    return scored[chosen]
