"""Upper bounds on the optimal score (``planner bound``): see ``docs/bounds.md``.

May import :mod:`planner.planning`, :mod:`planner.evaluation` and :mod:`planner.model`;
not :mod:`planner.solvers` (the same layer).
"""

from planner.bounds.api import BoundResult, upper_bound

__all__ = ["BoundResult", "upper_bound"]
