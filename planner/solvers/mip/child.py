"""CP-SAT in a child process that is killed at its deadline: a time limit that holds.

CP-SAT's own ``max_time_in_seconds`` is not a hard limit: one LNS task was seen to run 38.7 s
of an 8.3 s limit, and ``stop_search`` from another thread did not interrupt it either
(``docs/mip.md``, Limits). So the solve runs in a forked child process. The child streams
every improving solution (objective, bound, the values of all variables) to the parent over
a pipe and sends CP-SAT's final answer when it returns. The parent waits until the limit plus
:data:`GRACE_S`; past that, or when a stop is requested and the child does not answer within
:data:`GRACE_S`, it kills the child and keeps the last solution streamed (status
``FEASIBLE``, or ``UNKNOWN`` without one). The outcome says which (:attr:`CpOutcome.killed`).

The child is a plain ``os.fork`` (the model is inherited, not copied), not a
:mod:`multiprocessing` process: those cannot start from the daemonic workers of
``planner compare``'s pool, where an overrun was seen. It ignores SIGINT, so that Ctrl-C
reaches only the parent, which asks the child to stop (``stop_search``) and, at a second
Ctrl-C, kills it on the way out. Where fork is not safe (not Linux) CP-SAT runs in this
process as before, with its own limit only.

May import: ortools, :mod:`planner.solvers.budget`. It knows nothing of the MIP's model.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

from ortools.sat import cp_model_pb2
from ortools.sat.python import cp_model

from planner.solvers.budget import stop_requested

#: Seconds past CP-SAT's time limit (or past a stop request) before the child is killed:
#: CP-SAT normally returns within a few tenths of a second of either.
GRACE_S = 1.0
#: How often (s) the parent checks the deadline and the stop request between messages.
POLL_S = 0.05
#: Whether solves run in a forked child (Linux), else in this process.
FORK = sys.platform.startswith("linux")

#: Called with ``(objective, bound, solutions so far)`` at each streamed solution.
OnSolution = Callable[[float, float, int], None]


@dataclass(frozen=True)
class CpOutcome:
    """What a CP-SAT solve in the child process found.

    Attributes
    ----------
    status
        CP-SAT's status (``cp_model.OPTIMAL``, ``FEASIBLE``, ``INFEASIBLE``, ``UNKNOWN``,
        ``MODEL_INVALID``); ``FEASIBLE`` or ``UNKNOWN`` when the child was killed.
    objective_value, best_objective_bound
        CP-SAT's objective and bound (of the last streamed solution when killed).
    solution
        The value of every model variable, by proto index (empty without a solution).
    killed
        Whether the child overran its limit (or a stop) by more than :data:`GRACE_S` and
        was killed.
    wall_s
        Seconds from the start of the child to its answer or its kill.
    """

    status: int
    objective_value: float
    best_objective_bound: float
    solution: tuple[int, ...]
    killed: bool
    wall_s: float

    @property
    def status_name(self) -> str:
        """CP-SAT's name of :attr:`status` (``"OPTIMAL"``, ...)."""
        return str(cp_model_pb2.CpSolverStatus.Name(self.status))  # type: ignore[arg-type]

    def value(self, var: Any) -> int:
        """The value of a variable or literal (``~x`` too) in :attr:`solution`."""
        index = int(var.index)
        return self.solution[index] if index >= 0 else 1 - self.solution[-index - 1]


def _new_solver(parameters: Any) -> cp_model.CpSolver:
    """A CP-SAT solver with a copy of ``parameters``."""
    solver = cp_model.CpSolver()
    solver.parameters.parse_text_format(str(parameters))
    return solver


def _answer(solver: cp_model.CpSolver, status: Any) -> tuple[int, float, float, tuple[int, ...]]:
    """``(status, objective, bound, solution)`` of a finished solve (no solution unless
    OPTIMAL or FEASIBLE)."""
    solution: tuple[int, ...] = ()
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        solution = tuple(solver.response_proto.solution)
    return int(status), solver.objective_value, solver.best_objective_bound, solution


def _child(model: cp_model.CpModel, parameters: Any, out: Connection, control: Connection) -> None:
    """The forked child: solve, streaming each solution, and send the final answer."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    solver = _new_solver(parameters)

    def listen() -> None:  # a "stop" from the parent (or its end) stops the search
        with contextlib.suppress(EOFError, OSError):
            control.recv()
        solver.stop_search()

    threading.Thread(target=listen, daemon=True).start()
    status = solver.solve(model, _Streamer(out))
    out.send(("done", *_answer(solver, status)))
    out.close()


class _Streamer(cp_model.CpSolverSolutionCallback):
    """Sends each improving solution to the parent."""

    def __init__(self, out: Connection) -> None:
        super().__init__()
        self.out = out

    def on_solution_callback(self) -> None:
        solution = tuple(self.response_proto.solution)
        self.out.send(("sol", self.objective_value, self.best_objective_bound, solution))


def _fork(model: cp_model.CpModel, parameters: Any) -> tuple[int, Connection, Connection]:
    """Start the child; ``(pid, its answers, its stop line)``."""
    out_recv, out_send = mp.Pipe(duplex=False)
    ctl_recv, ctl_send = mp.Pipe(duplex=False)
    pid = os.fork()
    if pid == 0:  # the child: never returns into the parent's code
        code = 1
        try:
            out_recv.close()
            ctl_send.close()
            _child(model, parameters, out_send, ctl_recv)
            code = 0
        finally:
            os._exit(code)
    out_send.close()
    ctl_recv.close()
    return pid, out_recv, ctl_send


def solve_in_child(
    model: cp_model.CpModel,
    parameters: Any,
    on_solution: OnSolution | None = None,
    *,
    limit_s: float | None = None,
    grace_s: float = GRACE_S,
) -> CpOutcome:
    """Solve ``model`` with ``parameters`` (CP-SAT's ``SatParameters``) in a child process.

    The deadline is ``limit_s`` (default: ``parameters.max_time_in_seconds``) plus
    ``grace_s`` from the child's start; a stop request
    (:func:`planner.solvers.budget.stop_requested`) asks the child to stop and gives it
    ``grace_s`` more. ``on_solution`` runs in this process for each streamed solution.
    Without :data:`FORK`, :func:`solve_here`.
    """
    if not FORK:
        return solve_here(model, parameters, on_solution)
    t0 = time.monotonic()
    pid, answers, stop_line = _fork(model, parameters)
    limit = parameters.max_time_in_seconds if limit_s is None else limit_s
    deadline = t0 + limit + grace_s
    last: tuple[float, float, tuple[int, ...]] | None = None
    count, asked = 0, False
    try:
        while True:
            now = time.monotonic()
            if stop_requested() and not asked:
                asked, deadline = True, min(deadline, now + grace_s)
                _send_stop(stop_line)
            if now >= deadline:
                break
            if not answers.poll(min(POLL_S, deadline - now)):
                continue
            try:
                msg = answers.recv()
            except EOFError:  # the child died without an answer
                break
            if msg[0] == "done":
                _, status, objective, bound, solution = msg
                return CpOutcome(status, objective, bound, solution, False, time.monotonic() - t0)
            last, count = (msg[1], msg[2], msg[3]), count + 1
            if on_solution is not None:
                on_solution(msg[1], msg[2], count)
    finally:
        _end(pid, stop_line, answers, grace_s)
    # past the deadline (or the child died): keep what it streamed
    wall = time.monotonic() - t0
    if last is None:
        return CpOutcome(int(cp_model.UNKNOWN), 0.0, 0.0, (), True, wall)
    return CpOutcome(int(cp_model.FEASIBLE), last[0], last[1], last[2], True, wall)


def _send_stop(line: Connection) -> None:
    with contextlib.suppress(OSError):  # the child has already gone (BrokenPipeError)
        line.send("stop")


def _end(pid: int, stop_line: Connection, answers: Connection, grace_s: float) -> None:
    """Make sure the child is gone: it exits on its own after its answer (within
    ``grace_s``), else it is killed now; either way it is reaped."""
    stop_line.close()  # the child's listener sees EOF and stops a search still running
    answers.close()
    end = time.monotonic() + grace_s
    while os.waitpid(pid, os.WNOHANG) == (0, 0):
        if time.monotonic() >= end:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return
        time.sleep(0.002)


def solve_here(
    model: cp_model.CpModel, parameters: Any, on_solution: OnSolution | None = None
) -> CpOutcome:
    """CP-SAT in this process, stopped early on request (a watcher thread polls the stop
    request and calls ``stop_search``); only CP-SAT's own time limit holds."""
    solver = _new_solver(parameters)
    finished = threading.Event()

    def watch() -> None:
        while not finished.wait(POLL_S):
            if stop_requested():
                solver.stop_search()
                return

    watcher = threading.Thread(target=watch, name="mip-stop-watch", daemon=True)
    watcher.start()
    t0 = time.monotonic()
    try:
        status = solver.solve(model, _Relay(on_solution) if on_solution else None)
    finally:
        finished.set()
        watcher.join()
    return CpOutcome(*_answer(solver, status), False, time.monotonic() - t0)


class _Relay(cp_model.CpSolverSolutionCallback):
    """Hands each improving solution to ``on_solution`` (in-process solves)."""

    def __init__(self, on_solution: OnSolution) -> None:
        super().__init__()
        self.on_solution = on_solution
        self.count = 0

    def on_solution_callback(self) -> None:
        self.count += 1
        self.on_solution(self.objective_value, self.best_objective_bound, self.count)
