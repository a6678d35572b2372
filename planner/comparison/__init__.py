"""Comparison of planners on instances: batch runs, results tables and reports.

``compare(instances, methods, time_limit=, seeds=, workers=, out_dir=)`` runs every
method with the same budget and seeds, scores every plan with the evaluator and writes
``results.csv``, ``results.json``, ``report.md``, ``report.html`` and ``solutions/``.
It is also exported as :func:`planner.compare`.

Importing this package is light (no matplotlib, no torch).
"""

from planner.comparison.outcome import Comparison
from planner.comparison.runner import DEFAULT_METHODS, compare

__all__ = ["DEFAULT_METHODS", "Comparison", "compare"]
