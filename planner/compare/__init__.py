"""Comparison of planners on instances: batch runs, results tables and reports.

``compare(instances, methods, time_limit=, seeds=, workers=, out_dir=)`` runs every
method with the same budget and seeds, scores every plan with the evaluator and writes
``results.csv``, ``results.json``, ``report.md``, ``report.html`` and ``solutions/``.

Importing this package is light (no matplotlib, no torch). The package itself is
callable and forwards to :func:`compare`: importing a submodule binds the attribute
``planner.compare`` to this package, so ``from planner import compare`` may yield the
package rather than the function, and both must work.
"""

import sys
import types
from typing import Any

from planner.compare.runner import DEFAULT_METHODS, Comparison, compare

__all__ = ["DEFAULT_METHODS", "Comparison", "compare"]


class _CallablePackage(types.ModuleType):
    def __call__(self, *args: Any, **kwargs: Any) -> Comparison:
        return compare(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage
