"""Progress reports and stop requests: what a display sees, and how a solve ends early."""

from __future__ import annotations

import math

from planner.io.json_io import load_instance
from planner.solvers import solve
from planner.solvers.budget import Budget, clear_stop, request_stop, stop_requested
from planner.solvers.progress import Progress, report, tracked, tracking
from tests.helpers import ROOT


def test_report_is_a_no_op_without_tracking() -> None:
    assert not tracked()
    report(incumbent=1.0, bound=2.0, iterations=3)  # must not raise or leak


def test_incumbent_only_rises_and_bound_only_falls() -> None:
    with tracking("x") as progress:
        report(incumbent=5.0, bound=10.0)
        report(incumbent=4.0, bound=11.0, iterations=7, phase="p")
        report(incumbent=math.nan)
        assert (progress.incumbent, progress.bound, progress.iterations) == (5.0, 10.0, 7)
        assert progress.phase == "p" and abs(progress.gap() - 0.5) < 1e-12  # type: ignore[operator]
    assert not tracked()


def test_status_line_names_what_is_known() -> None:
    line = Progress(method="mip", incumbent=90.0, bound=100.0, iterations=3).line()
    assert "mip" in line and "best 90.000" in line and "bound 100.000" in line
    assert "gap 10.00 %" in line and "3 iterations" in line


def test_heuristic_reports_its_incumbent() -> None:
    inst = load_instance(ROOT / "instances" / "paper-m.json")
    with tracking("heuristic") as progress:
        result = solve(inst, "heuristic", time_limit=30, params={"max_iterations": 20})
    assert progress.iterations == 20
    assert progress.incumbent is not None
    assert abs(progress.incumbent - result.score) < 1e-6 * abs(result.score)


def test_a_stop_request_spends_every_budget() -> None:
    clear_stop()
    budget = Budget(3600.0)
    assert not budget.done() and budget.left() > 0
    request_stop()
    try:
        assert stop_requested() and budget.done() and budget.left() == 0.0
        inst = load_instance(ROOT / "instances" / "paper-m.json")
        result = solve(inst, "heuristic", time_limit=3600)  # returns at once, still a plan
        assert result.evaluation.feasible and result.runtime_s < 600
    finally:
        clear_stop()
    assert not Budget(1.0).done()


def test_a_stop_request_interrupts_a_running_cp_sat_solve() -> None:
    """CP-SAT watches only its own time limit; the stop request reaches it through the
    watcher thread. The stop is sent once CP-SAT has reported a solution (paper-m is not
    proved within minutes, so only the stop can end the solve early)."""
    import threading
    import time

    inst = load_instance(ROOT / "instances" / "paper-m.json")
    clear_stop()
    with tracking("mip") as progress:

        def stop_once_cp_sat_runs() -> None:
            end = time.monotonic() + 300
            while progress.phase != "CP-SAT" and time.monotonic() < end:
                time.sleep(0.05)
            request_stop()

        watcher = threading.Thread(target=stop_once_cp_sat_runs, daemon=True)
        watcher.start()
        try:
            result = solve(inst, "mip", time_limit=600, params={"workers": 1})
        finally:
            clear_stop()
    watcher.join(timeout=5)
    assert progress.phase in ("CP-SAT", "done")
    assert result.evaluation.feasible and result.status.value == "FEASIBLE"
    assert result.runtime_s < 300  # ended by the request, far before its 600 s limit
    assert progress.incumbent is not None and progress.bound is not None
