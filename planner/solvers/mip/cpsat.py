"""Running CP-SAT for the MIP: its parameters, a hard time limit, stopping on request,
reporting progress."""

from __future__ import annotations

from ortools.sat.python import cp_model

from planner.solvers.mip.child import CpOutcome, solve_in_child
from planner.solvers.mip.model import MipModel
from planner.solvers.progress import report as report_progress
from planner.solvers.progress import tracked as progress_tracked

#: Deterministic-time cap of presolve probing.
PROBING_DTIME = 0.05


def make_solver(limit: float, seed: int, workers: int, log: bool) -> cp_model.CpSolver:
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = max(0.01, limit)
    solver.parameters.random_seed = seed
    solver.parameters.num_workers = workers
    solver.parameters.log_search_progress = log
    # Probing with huge time domains can creep for seconds on tiny models.
    solver.parameters.presolve_probing_deterministic_time_limit = PROBING_DTIME
    solver.parameters.cp_model_probing_level = 0
    # One graph_dec_lns task was seen to run 38.7 s of an 8.3 s limit on paper-m (CP-SAT's
    # task timing log, 2026-12-12; 3 of ~25 runs overran so): leave that subsolver out.
    solver.parameters.ignore_subsolvers.append("graph_dec_lns")
    return solver


def solve_stoppable(solver: cp_model.CpSolver, model: MipModel) -> CpOutcome:
    """``solver.solve(model)`` with a time limit that holds, stopped early on request (Ctrl-C).

    The solve runs in a child process killed at ``solver``'s time limit plus a grace
    (:func:`planner.solvers.mip.child.solve_in_child`): CP-SAT's own limit can be overrun
    by tens of seconds. While a progress display is tracking the solve, each improving
    CP-SAT solution is reported to it (as scores).
    """
    reporter = _Reporter(model) if progress_tracked() else None
    return solve_in_child(model.model, solver.parameters, reporter)


class _Reporter:
    """Reports CP-SAT's improving solutions (as scores) to the progress display."""

    def __init__(self, model: MipModel) -> None:
        self.model = model

    def __call__(self, objective: float, bound: float, count: int) -> None:
        report_progress(
            incumbent=self.model.score_of(objective) - self.model.eps,
            bound=self.model.score_of(bound) + self.model.eps,
            iterations=count,
            phase="CP-SAT",
        )
