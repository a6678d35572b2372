"""Time budgets: one object that every search loop asks whether it may go on.

Like PyVRP's ``MaxRuntime``, a :class:`Budget` is made once per solve from the time
limit and handed down; loops call :meth:`Budget.done` (or read :meth:`Budget.left`)
instead of comparing ``time.perf_counter()`` with a deadline float of their own. A budget
can be split (:meth:`Budget.first`, :meth:`Budget.sub`) so that a phase gets part of it, and it
takes an injectable clock so that tests check it without sleeping.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

Clock = Callable[[], float]

# Set by request_stop (the CLI's Ctrl-C handler, or any thread of a library user): every
# budget then reads as spent, so each search loop ends the way it does at its time limit
# and the solver returns the best plan it has. Process-wide on purpose: a signal handler
# cannot reach the budgets of a running solve.
_STOP = threading.Event()


def request_stop() -> None:
    """Ask the running solve(s) to stop now and return their best plan so far."""
    _STOP.set()


def clear_stop() -> None:
    """Forget an earlier stop request (a new solve starts with one cleared)."""
    _STOP.clear()


def stop_requested() -> bool:
    """Whether :func:`request_stop` was called since the last :func:`clear_stop`."""
    return _STOP.is_set()


@dataclass(frozen=True)
class Budget:
    """A wall-clock budget of ``seconds`` from the moment it is made.

    Attributes
    ----------
    seconds
        The allowance; ``math.inf`` for no limit (an iteration budget stops the search).
    clock
        Seconds from an arbitrary origin; :func:`time.perf_counter` unless a test fakes it.
    start
        The clock's reading when the budget was made.
    """

    seconds: float
    clock: Clock = field(default=time.perf_counter, repr=False, compare=False)
    start: float = field(default=math.nan)

    def __post_init__(self) -> None:
        if not self.seconds >= 0:  # also rejects NaN
            raise ValueError(f"a budget needs seconds >= 0, got {self.seconds}")
        if math.isnan(self.start):
            object.__setattr__(self, "start", self.clock())

    @classmethod
    def until(cls, deadline: float, clock: Clock = time.perf_counter) -> Budget:
        """The budget that ends at the clock reading ``deadline``."""
        now = clock()
        return cls(max(0.0, deadline - now), clock, now)

    @property
    def deadline(self) -> float:
        """The clock reading at which the budget runs out."""
        return self.start + self.seconds

    def elapsed(self) -> float:
        """Seconds since the budget was made."""
        return self.clock() - self.start

    def left(self) -> float:
        """Seconds left (never negative; 0 once a stop was requested)."""
        if _STOP.is_set():
            return 0.0
        return max(0.0, self.deadline - self.clock())

    def done(self) -> bool:
        """Whether the budget has run out (or a stop was requested)."""
        return _STOP.is_set() or self.clock() >= self.deadline

    def first(self, fraction: float) -> Budget:
        """The first ``fraction`` of this budget: same start, ``fraction * seconds`` long.

        A solver that keeps a margin for its last step searches on ``first(0.97)`` and
        finishes on the whole budget; both measure :meth:`elapsed` from the same start.
        """
        _check_fraction(fraction)
        return Budget(fraction * self.seconds, self.clock, self.start)

    def sub(self, seconds: float) -> Budget:
        """A budget of ``seconds`` from now, capped at what is left."""
        return Budget(min(self.left(), max(0.0, seconds)), self.clock)


def _check_fraction(fraction: float) -> None:
    if not 0.0 <= fraction <= 1.0:  # also rejects NaN
        raise ValueError(f"fraction must lie in [0, 1], got {fraction}")
