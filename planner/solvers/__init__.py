"""The solver registry: every method is a plain function with one signature.

A solver is ``solve(instance, *, time_limit, seed, params) -> SolveResult``. Add
your own by putting it in :data:`SOLVERS`; heavy solvers are imported on first use
so that ``planner evaluate`` does not load torch. This module is the one place where a
built-in method's module is named: :func:`solver_available` and :func:`params_class`
look it up here.
"""

from __future__ import annotations

import importlib
import importlib.util
import time
from collections.abc import Mapping
from typing import Any, NamedTuple, Protocol

from planner.model.errors import InputError
from planner.model.instance import Instance
from planner.solvers.params import ParamsObject, params_dict, parse_params
from planner.solvers.progress import report_result
from planner.solvers.result import SolveResult


class Solver(Protocol):
    def __call__(
        self, instance: Instance, *, time_limit: float, seed: int, params: Mapping[str, Any]
    ) -> SolveResult: ...


class Entry(NamedTuple):
    """Where a built-in method lives: its module, solve function and params class."""

    module: str
    function: str
    params: str


#: The built-in methods. ``params`` names the module's params class (a frozen dataclass,
#: see :mod:`planner.solvers.params`); a module without it takes a free-form mapping.
BUILTIN: dict[str, Entry] = {
    "greedy": Entry("planner.solvers.greedy", "solve_greedy", "GreedyParams"),
    "mip": Entry("planner.solvers.mip.solver", "solve_mip", "MipParams"),
    "heuristic": Entry("planner.solvers.heuristic", "solve_heuristic", "HeuristicParams"),
    "mcts": Entry("planner.solvers.mcts", "solve_mcts", "MctsParams"),
    "hybrid": Entry("planner.solvers.hybrid.solver", "solve_hybrid", "HybridParams"),
    "ortools": Entry("planner.solvers.ortools", "solve_ortools", "OrtoolsParams"),
}


def _lazy(entry: Entry) -> Solver:
    def solver(
        instance: Instance, *, time_limit: float, seed: int, params: Mapping[str, Any]
    ) -> SolveResult:
        fn = getattr(importlib.import_module(entry.module), entry.function)
        result: SolveResult = fn(instance, time_limit=time_limit, seed=seed, params=params)
        return result

    solver.__name__ = entry.function
    solver.__doc__ = f"Lazy entry for :func:`{entry.module}.{entry.function}`."
    return solver


#: The least a solver is handed after the time its first import took (seconds).
MIN_TIME_LIMIT_S = 0.05

SOLVERS: dict[str, Solver] = {method: _lazy(entry) for method, entry in BUILTIN.items()}

#: What ``solve`` runs when no method is named: the iterated local search, which scores
#: best or tied-best on every bundled paper instance at 10 s (README's headline; MCTS
#: ties it, the MIP proves paper-s only, the hybrid's RL flights cost 0.2-3.5 %), and
#: which starts from the greedy plan, so it is never worse than greedy at any time limit.
DEFAULT_METHOD = "heuristic"


def _check_method(method: str) -> None:
    if method not in SOLVERS:
        raise InputError(
            f"unknown method (choose from {', '.join(sorted(SOLVERS))})", field="method", id=method
        )


def solver_available(method: str) -> bool:
    """Whether ``method`` can run here: registered, and (for a built-in) its module is
    importable. Checked without importing the module itself."""
    if method not in SOLVERS:
        return False
    entry = BUILTIN.get(method)
    if entry is None:
        return True
    try:
        return importlib.util.find_spec(entry.module) is not None
    except ImportError:  # a parent package is missing
        return False


def params_class(method: str) -> type[Any] | None:
    """The params class of ``method`` (imports its module, runs nothing); ``None`` for a
    method that takes a free-form mapping (one added to :data:`SOLVERS`, or a built-in
    module without the class).

    Raises
    ------
    InputError
        For an unknown method.
    """
    _check_method(method)
    entry = BUILTIN.get(method)
    if entry is None:
        return None
    cls: type[Any] | None = getattr(importlib.import_module(entry.module), entry.params, None)
    return cls


def solve(
    instance: Instance,
    method: str = DEFAULT_METHOD,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | ParamsObject | None = None,
) -> SolveResult:
    """Solve ``instance`` with a registered method; the result is scored by the evaluator.

    ``params`` is a mapping of the method's parameters or its params object
    (:func:`params_class`); either is checked before the solve starts.

    Raises
    ------
    InputError
        For an unknown method, a non-positive time limit, or a parameter the method does
        not have or whose value it rejects (``field`` is ``params.KEY``).
    """
    started = time.perf_counter()
    _check_method(method)
    if not time_limit > 0:
        raise InputError(f"must be > 0, got {time_limit}", field="time_limit")
    cls = params_class(method)  # the first use imports the module (OR-Tools, numba, ...)
    checked = parse_params(cls, params, method) if cls is not None else None
    if params is None or isinstance(params, Mapping):
        raw = dict(params or {})
    elif checked is not None:  # a params object travels as its fields
        raw = params_dict(checked)
    else:
        raise InputError("this method takes a mapping", field="params", id=method)
    # that import is part of the time limit: the solver gets what is left
    left = max(MIN_TIME_LIMIT_S, time_limit - (time.perf_counter() - started))
    result = SOLVERS[method](instance, time_limit=left, seed=seed, params=raw)
    if result.evaluation.feasible:  # the evaluator's score of the returned plan, last
        report_result(result.score, result.bound)
    return result
