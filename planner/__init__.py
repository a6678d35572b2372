"""Truck–drone last-mile delivery planner.

The library API::

    from planner import load_instance, solve, evaluate, compare

    instance = load_instance("instances/paper-m.json")
    result = solve(instance, "greedy", time_limit=10, seed=0)
    print(result.status, result.score)          # scored by the evaluator
    print(evaluate(instance, result.solution).to_dict())

Solvers live in :data:`planner.solvers.SOLVERS`; scores come only from
:func:`planner.evaluation.evaluator.evaluate`.
"""

from __future__ import annotations

import time

#: When ``planner`` was first imported: ``planner solve`` counts its time limit from here,
#: so that start-up is part of it (the interpreter's own start, ~0.03 s, is not).
IMPORTED_AT = time.perf_counter()

from typing import Any

from planner.evaluation.evaluator import Evaluation, evaluate
from planner.io.json_io import load_instance, load_solution, save_solution
from planner.model.errors import InputError
from planner.model.instance import Instance
from planner.model.solution import Route, Solution, Sortie
from planner.solvers import SOLVERS, solve
from planner.solvers.result import SolveResult, Status

__all__ = [
    "SOLVERS",
    "Comparison",
    "Evaluation",
    "InputError",
    "Instance",
    "Route",
    "Solution",
    "SolveResult",
    "Sortie",
    "Status",
    "compare",
    "evaluate",
    "load_instance",
    "load_solution",
    "save_solution",
    "solve",
]


def __getattr__(name: str) -> Any:
    # The comparison runner is loaded on first use, to keep `import planner` light.
    if name in ("compare", "Comparison"):
        import planner.comparison

        return getattr(planner.comparison, name)
    raise AttributeError(f"module 'planner' has no attribute {name!r}")
