"""The upper bound that ``planner solve`` computes beside the solver, in a second process.

The bound (:func:`planner.bounds.upper_bound`) and the search both want the whole time
limit: on paper-l the bound needs ~10 s to come within 1 % while 2 s leave it at +220 %.
Run one after the other they would share the limit; run side by side (the search is
single-threaded) each gets all of it. The child runs at a lower priority, and only for
limits of at least :data:`MIN_SECONDS` (a shorter bound is too weak to be worth a core).
Where the second core is busy with other work the bound gets little of it and may arrive
unconverged (weak) or not in time (then none is reported): measured on paper-l at a 6 s
limit on the shared 2-core machine with two other jobs running.
It is forked before the solver starts (no threads yet, numba not imported), ignores Ctrl-C
(the parent stops it) and sends one ``(bound, method)`` pair through a pipe. Anything that
goes wrong in the child only means no bound: the solve itself never depends on it.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import time
from multiprocessing.connection import Connection
from types import TracebackType

from planner.model.instance import Instance

#: The least solver time (s) for which ``planner solve`` computes the side bound: at 1-2 s
#: its column generation has not converged even on paper-m (1 s: 2,146 against 782.8).
MIN_SECONDS = 3.0
#: The child stops this share of its time before the deadline (at a lower priority beside a
#: busy solver the bound overshot an 8.5 s limit by 2.2 s), and the parent waits this long past
#: the deadline, so that a bound finishing with the solver counts.
CHILD_MARGIN = 0.3
GRACE_S = 0.3


def _child(instance: Instance, deadline_s: float, conn: Connection) -> None:
    """Compute the bound until ``deadline_s`` (``time.time()`` clock) and send it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A lower priority: on a busy machine the solver, not the bound, keeps its time limit
    # (measured: at --time-limit 2 on a loaded 2-core machine the hybrid ran 3.1-3.5 s
    # beside an equal-priority bound, 2.2 s alone).
    with contextlib.suppress(OSError, AttributeError):
        os.nice(5)
    try:
        from planner.bounds import upper_bound

        left = deadline_s - time.time()
        left -= CHILD_MARGIN * max(left, 0.0)
        if left > 0.2:
            result = upper_bound(instance, time_limit=left)
            conn.send((float(result.bound), result.method))
    finally:
        conn.close()


class SideBound:
    """A bound computed in a child process until ``deadline_s`` (``time.time()`` clock).

    Use as a context manager around the solve; :meth:`collect` waits for the bound until
    the deadline (plus :data:`GRACE_S`): a solver that returns early (greedy) waits for it,
    unless it converged sooner; ``__exit__`` always stops the child.
    """

    def __init__(self, instance: Instance, deadline_s: float) -> None:
        self.deadline_s = deadline_s
        ctx = (
            multiprocessing.get_context("fork")
            if "fork" in multiprocessing.get_all_start_methods()
            else multiprocessing.get_context("spawn")
        )
        self._recv, send = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_child, args=(instance, deadline_s, send), daemon=True)
        self._proc.start()
        send.close()  # the child holds the only writer: EOF when it exits without sending

    def collect(self) -> tuple[float, str] | None:
        """The ``(bound, method)`` pair, or None when the child had none in time."""
        try:
            if self._recv.poll(max(0.0, self.deadline_s + GRACE_S - time.time())):
                bound, method = self._recv.recv()
                return float(bound), str(method)
        except (EOFError, OSError):
            pass
        return None

    def stop(self) -> None:
        """Stop the child (if it still runs) and release the pipe."""
        if self._proc.is_alive():
            self._proc.terminate()
        self._proc.join(timeout=1.0)
        self._recv.close()

    def __enter__(self) -> SideBound:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()
