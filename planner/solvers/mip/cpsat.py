"""Running CP-SAT for the MIP: its parameters, stopping on request, reporting progress."""

from __future__ import annotations

import threading
from typing import Any

from ortools.sat.python import cp_model

from planner.solvers.budget import stop_requested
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


def solve_stoppable(solver: cp_model.CpSolver, model: MipModel) -> Any:
    """``solver.solve(model)``, stopped early when a stop is requested (Ctrl-C).

    CP-SAT only looks at its own time limit, so a watcher thread polls the stop request
    and calls ``stop_search``. While a progress display is tracking the solve, a solution
    callback also reports each improving CP-SAT solution (only then: the callback is
    the one thing that could change how CP-SAT runs, and plain solves stay as they were).
    """
    finished = threading.Event()

    def watch() -> None:
        while not finished.wait(0.05):
            if stop_requested():
                solver.stop_search()
                return

    watcher = threading.Thread(target=watch, name="mip-stop-watch", daemon=True)
    watcher.start()
    try:
        if progress_tracked():
            return solver.solve(model.model, _Reporter(model))
        return solver.solve(model.model)
    finally:
        finished.set()
        watcher.join()


class _Reporter(cp_model.CpSolverSolutionCallback):
    """Reports CP-SAT's improving solutions (as scores) to the progress display."""

    def __init__(self, model: MipModel) -> None:
        super().__init__()
        self.model = model
        self.count = 0

    def on_solution_callback(self) -> None:
        self.count += 1
        report_progress(
            incumbent=self.model.score_of(self.objective_value) - self.model.eps,
            bound=self.model.score_of(self.best_objective_bound) + self.model.eps,
            iterations=self.count,
            phase="CP-SAT",
        )
