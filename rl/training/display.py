"""What ``planner train`` shows while it trains: steps, agent-steps/s and the latest return.

A rich progress bar on stderr, drawn only when stderr is a terminal (``--no-progress``
turns it off); it reads the numbers the training loop already keeps and changes nothing
about training.
"""

from __future__ import annotations

import math
import time
from typing import Any


class TrainDisplay:
    """A progress bar over ``total`` agent-steps, starting at ``done`` (a resumed run)."""

    def __init__(self, total: int, done: int = 0, console: Any = None) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeRemainingColumn,
        )

        self.latest_return = math.nan
        self._t0, self._n0 = time.perf_counter(), done
        self._bar: Any = Progress(
            TextColumn("[bold]train[/]"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]}"),
            TextColumn("{task.fields[ret]}"),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console if console is not None else Console(stderr=True),
            transient=False,
        )
        self._bar.start()
        self._task = self._bar.add_task("", total=total, completed=done, rate="", ret="")

    def update(self, steps: int) -> None:
        """Show ``steps`` done, the rate since the start and the latest mean return."""
        elapsed = max(time.perf_counter() - self._t0, 1e-9)
        rate = (steps - self._n0) / elapsed
        ret = "" if math.isnan(self.latest_return) else f"return {self.latest_return:.2f}"
        self._bar.update(self._task, completed=steps, rate=f"{rate:,.0f} agent-steps/s", ret=ret)

    def close(self, steps: int) -> None:
        """Draw the last state and stop the bar."""
        self.update(steps)
        self._bar.stop()
