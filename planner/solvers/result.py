"""What every solver returns: the plan, its evaluation and how the search went."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

from planner.evaluation.evaluator import Evaluation, evaluate
from planner.model.instance import Instance
from planner.model.solution import Solution
from planner.solvers.budget import Budget


class Status(StrEnum):
    """Outcome of a solve.

    ``OPTIMAL``: feasible and proven optimal. ``FEASIBLE``: feasible, not proven.
    ``INFEASIBLE``: proven that no feasible plan exists. ``NOT_FOUND``: no feasible
    plan found (the best infeasible one is returned).
    """

    OPTIMAL = "OPTIMAL"
    FEASIBLE = "FEASIBLE"
    INFEASIBLE = "INFEASIBLE"
    NOT_FOUND = "NOT_FOUND"


@dataclass(frozen=True)
class SolveResult:
    """A solver's plan, re-scored by the evaluator.

    Attributes
    ----------
    solution, evaluation
        The plan and the evaluator's verdict on it; ``evaluation.score`` is the score.
    status
        See :class:`Status`.
    runtime_s
        Wall-clock seconds of the solve.
    claimed_score
        The score the solver believed its plan had; tests check it equals the
        evaluator's.
    bound
        A proven upper bound on the optimal score, when the solver has one.
    iterations
        Search iterations (rollouts, local-search moves, ...), solver-specific.
    history
        ``(seconds, best score)`` pairs: the best-so-far curve.
    info
        Solver-specific details (e.g. fallbacks, MIP gap).
    """

    method: str
    seed: int
    solution: Solution
    evaluation: Evaluation
    status: Status
    runtime_s: float
    claimed_score: float
    bound: float | None = None
    iterations: int = 0
    history: tuple[tuple[float, float], ...] = ()
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def score(self) -> float:
        return self.evaluation.score

    @property
    def gap(self) -> float | None:
        """Relative gap ``(bound - score) / max(|bound|, 1e-9)``, when a bound is known."""
        if self.bound is None or not math.isfinite(self.bound):
            return None
        return max(0.0, self.bound - self.score) / max(abs(self.bound), 1e-9)

    def with_bound(self, bound: float, method: str) -> SolveResult:
        """This result with a further proven upper bound: the tighter of the two is kept
        (``info["bound_method"]`` names the one that gave it)."""
        if self.bound is not None and self.bound <= bound:
            return self
        return replace(self, bound=bound, info={**self.info, "bound_method": method})


def make_result(
    instance: Instance,
    solution: Solution,
    *,
    method: str,
    seed: int,
    started: float | Budget,
    claimed_score: float | None = None,
    proven_optimal: bool = False,
    proven_infeasible: bool = False,
    bound: float | None = None,
    iterations: int = 0,
    history: tuple[tuple[float, float], ...] = (),
    info: Mapping[str, Any] | None = None,
) -> SolveResult:
    """Evaluate ``solution`` and wrap it.

    ``started`` is the solve's :class:`~planner.solvers.budget.Budget` (its elapsed time
    is the runtime) or a ``time.perf_counter()`` value taken when the solve began.
    """
    evaluation = evaluate(instance, solution)
    runtime = started.elapsed() if isinstance(started, Budget) else time.perf_counter() - started
    if proven_infeasible:
        status = Status.INFEASIBLE
    elif not evaluation.feasible:
        status = Status.NOT_FOUND
    else:
        status = Status.OPTIMAL if proven_optimal else Status.FEASIBLE
    return SolveResult(
        method=method,
        seed=seed,
        solution=solution,
        evaluation=evaluation,
        status=status,
        runtime_s=runtime,
        claimed_score=evaluation.score if claimed_score is None else claimed_score,
        bound=bound,
        iterations=iterations,
        history=history,
        info=dict(info or {}),
    )
