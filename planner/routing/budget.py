"""What the routing searches need of a time budget: whether it has run out.

The solvers hand the searches a :class:`planner.solvers.budget.Budget`, but routing sits
below the solvers layer (the import contracts in ``pyproject.toml``), so it names only
this protocol. ``None`` where a budget is expected means no time limit.
"""

from __future__ import annotations

from typing import Protocol


class TimeBudget(Protocol):
    """Anything that says whether the time is up (a ``Budget``, or a test's stand-in)."""

    def done(self) -> bool:
        """Whether the budget has run out."""
        ...


def out_of_time(budget: TimeBudget | None) -> bool:
    """Whether ``budget`` has run out (never, for ``None``)."""
    return budget is not None and budget.done()
