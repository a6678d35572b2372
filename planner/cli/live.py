"""What ``planner solve`` shows while it works, and how it stops on Ctrl-C.

:func:`live_status` draws one status line on stderr (elapsed, method, incumbent, bound,
gap, iterations), refreshed four times a second, when stderr is a terminal and the user
did not ask for ``--quiet``; otherwise it prints nothing. :func:`stop_on_interrupt`
turns the first Ctrl-C into a stop request (every search ends as if its time were up
and the best plan so far comes back); a second Ctrl-C aborts at once.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from types import FrameType

from planner.solvers.budget import clear_stop, request_stop
from planner.solvers.progress import Progress, tracking


@contextmanager
def live_status(method: str, enabled: bool) -> Iterator[Progress]:
    """Track the solve run inside; show its status line when ``enabled`` and on a tty."""
    with tracking(method) as progress:
        if not (enabled and sys.stderr.isatty()):
            yield progress
            return
        from rich.console import Console
        from rich.live import Live
        from rich.text import Text

        class _Line:
            def __rich__(self) -> Text:
                return Text(progress.line(), style="cyan")

        console = Console(stderr=True)
        with Live(_Line(), console=console, refresh_per_second=4, transient=True):
            yield progress


@dataclass
class Interrupt:
    """Whether the solve was interrupted (set by the first Ctrl-C)."""

    requested: bool = False


@contextmanager
def stop_on_interrupt() -> Iterator[Interrupt]:
    """Inside: the first SIGINT requests a stop, the second raises KeyboardInterrupt."""
    state = Interrupt()
    clear_stop()

    def handle(signum: int, frame: FrameType | None) -> None:
        if state.requested:
            raise KeyboardInterrupt
        state.requested = True
        request_stop()

    previous = signal.signal(signal.SIGINT, handle)
    try:
        yield state
    finally:
        signal.signal(signal.SIGINT, previous)
        clear_stop()
