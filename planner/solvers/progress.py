"""Live progress of a solve: solvers report into it, a display (``planner solve``) reads it.

Solvers call :func:`report` when they find a better plan, prove a bound or finish a round
of their search; it is a no-op unless a caller is :func:`tracking` a solve. The record is
process-wide, like a logger, because the MIP reports from CP-SAT's own threads and the
display reads from a refresh thread. Reporting never changes what a solver does.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field


@dataclass
class Progress:
    """What is known about the running solve.

    Attributes
    ----------
    method
        The registered method being run.
    incumbent
        The best score found so far (the solver's own claim; the evaluator re-scores the
        final plan).
    bound
        A proven upper bound on the optimal score, where the method has one.
    iterations
        Search rounds so far (rollouts, ILS rounds, CP-SAT solutions, flown stops).
    phase
        What the solver is doing now, in a word or two.
    """

    method: str = ""
    incumbent: float | None = None
    bound: float | None = None
    iterations: int = 0
    phase: str = ""
    started: float = field(default_factory=time.perf_counter)

    def elapsed(self) -> float:
        """Seconds since tracking started."""
        return time.perf_counter() - self.started

    def gap(self) -> float | None:
        """``(bound - incumbent) / |bound|`` when both are known."""
        if self.incumbent is None or self.bound is None or not math.isfinite(self.bound):
            return None
        return max(0.0, self.bound - self.incumbent) / max(abs(self.bound), 1e-9)

    def line(self) -> str:
        """A one-line status: elapsed, method, incumbent, bound and gap, iterations."""
        parts = [f"{self.elapsed():6.1f} s", self.method or "solve"]
        if self.phase:
            parts.append(self.phase)
        if self.incumbent is not None:
            parts.append(f"best {self.incumbent:,.3f}")
        if self.bound is not None and math.isfinite(self.bound):
            parts.append(f"bound {self.bound:,.3f}")
        gap = self.gap()
        if gap is not None:
            parts.append(f"gap {100 * gap:.2f} %")
        if self.iterations:
            parts.append(f"{self.iterations:,} iterations")
        return "  ".join(parts)


_LOCK = threading.Lock()
_current: Progress | None = None


@contextmanager
def tracking(method: str) -> Iterator[Progress]:
    """Record what the solve run inside this block reports."""
    global _current
    progress = Progress(method=method)
    with _LOCK:
        previous, _current = _current, progress
    try:
        yield progress
    finally:
        with _LOCK:
            _current = previous


def tracked() -> bool:
    """Whether a caller is tracking the running solve (a display is showing it)."""
    return _current is not None


def report(
    *,
    incumbent: float | None = None,
    bound: float | None = None,
    iterations: int | None = None,
    phase: str | None = None,
) -> None:
    """Tell the display about the running solve (no-op when nothing is tracking).

    ``incumbent`` only ever moves up and ``bound`` only down: a solver may report every
    candidate it scores and the display still shows the best.
    """
    progress = _current
    if progress is None:
        return
    better = incumbent is not None and math.isfinite(incumbent)
    if better and (progress.incumbent is None or incumbent > progress.incumbent):  # type: ignore[operator]
        progress.incumbent = incumbent
    if bound is not None and (progress.bound is None or bound < progress.bound):
        progress.bound = bound
    if iterations is not None:
        progress.iterations = iterations
    if phase is not None:
        progress.phase = phase


def report_result(score: float, bound: float | None) -> None:
    """The evaluator's score of the returned plan: it replaces the solvers' claims, which
    may differ from it in the last digits, or be of a plan the final polish improved."""
    progress = _current
    if progress is None:
        return
    progress.incumbent = score
    if bound is not None:
        progress.bound = bound
    progress.phase = "done"
