"""The solver registry: every method is a plain function with one signature.

A solver is ``solve(instance, *, time_limit, seed, params) -> SolveResult``. Add
your own by putting it in :data:`SOLVERS`; heavy solvers are imported on first use
so that ``planner evaluate`` does not load torch.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any, Protocol

from planner.model.errors import InputError
from planner.model.instance import Instance
from planner.solvers.result import SolveResult


class Solver(Protocol):
    def __call__(
        self, instance: Instance, *, time_limit: float, seed: int, params: Mapping[str, Any]
    ) -> SolveResult: ...


def _lazy(module: str, function: str) -> Solver:
    def solver(
        instance: Instance, *, time_limit: float, seed: int, params: Mapping[str, Any]
    ) -> SolveResult:
        fn = getattr(importlib.import_module(module), function)
        result: SolveResult = fn(instance, time_limit=time_limit, seed=seed, params=params)
        return result

    solver.__name__ = function
    solver.__doc__ = f"Lazy entry for :func:`{module}.{function}`."
    return solver


SOLVERS: dict[str, Solver] = {
    "greedy": _lazy("planner.solvers.greedy", "solve_greedy"),
    "mip": _lazy("planner.solvers.mip.solver", "solve_mip"),
    "heuristic": _lazy("planner.solvers.heuristic", "solve_heuristic"),
    "mcts": _lazy("planner.solvers.mcts", "solve_mcts"),
    "hybrid": _lazy("planner.solvers.hybrid.solver", "solve_hybrid"),
}

DEFAULT_METHOD = "hybrid"


def solve(
    instance: Instance,
    method: str = DEFAULT_METHOD,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | None = None,
) -> SolveResult:
    """Solve ``instance`` with a registered method; the result is scored by the evaluator.

    Raises
    ------
    InputError
        For an unknown method or a non-positive time limit.
    """
    if method not in SOLVERS:
        raise InputError(
            f"unknown method (choose from {', '.join(sorted(SOLVERS))})", field="method", id=method
        )
    if not time_limit > 0:
        raise InputError(f"must be > 0, got {time_limit}", field="time_limit")
    return SOLVERS[method](instance, time_limit=time_limit, seed=seed, params=dict(params or {}))
