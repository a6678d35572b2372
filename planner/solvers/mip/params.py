"""The parameters of :func:`planner.solvers.mip.solver.solve_mip`."""

from __future__ import annotations

from dataclasses import dataclass

from planner.solvers.params import above, at_least

#: Default CP-SAT workers: the project's machines have two cores.
WORKERS = 2
#: Most near-optimal plans re-timed in floating point by the polish step.
POLISH_CAP = 200


@dataclass(frozen=True)
class MipParams:
    """Parameters of :func:`~planner.solvers.mip.solver.solve_mip`.

    Attributes
    ----------
    workers
        CP-SAT's ``num_workers``.
    scale
        Time ticks per minute of the integer model; ``None`` chooses it from the data.
    hint
        Hint CP-SAT with the best plan so far (the greedy plan at first).
    polish_cap
        Most near-optimal plans re-timed in floating point after an optimal solve.
    log
        Print CP-SAT's search log.
    same_duration
        Candidate mode; ``None`` chooses it (Pareto schedules first, then one per
        duration under a binding balance). ``False`` alone is inexact under a binding
        balance and for tests only.
    subsets
        Run the exact subset DP first (one or two trucks, at most 14 parking points):
        it proves the optimum when the best plan without balance is balanced, and
        otherwise gives CP-SAT its bound as a cap (``docs/mip.md``).
    splits
        When the DP's best plan is unbalanced, search the splits it left open exactly
        first (two trucks, no delivery near the horizon; :mod:`~.splits`).
    """

    workers: int = WORKERS
    scale: float | None = None
    hint: bool = True
    polish_cap: int = POLISH_CAP
    log: bool = False
    same_duration: bool | None = None
    subsets: bool = True
    splits: bool = True

    def __post_init__(self) -> None:
        at_least("workers", self.workers, 1)
        above("scale", self.scale, 0)
        at_least("polish_cap", self.polish_cap, 0)
