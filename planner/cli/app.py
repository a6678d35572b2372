"""The ``planner`` Typer app and the decorator that gives every command the same exit rules.

Exit status: 0 success, 2 bad input or arguments (one line on stderr, no traceback),
3 no feasible plan (the best infeasible one is still written), 130 interrupted (the best
plan found so far is still written).
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from typing import Any

import typer
import typer.core
from rich.console import Console

from planner.model.errors import InputError

app = typer.Typer(
    name="planner",
    help="Truck–drone last-mile delivery planner: solve, evaluate, generate, compare.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
console = Console()
EXIT_INFEASIBLE = 3
#: Exit status after Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130


def _command(
    name: str | None = None, cls: type[typer.core.TyperCommand] | None = None
) -> Callable[[Callable[..., int]], Callable[..., None]]:
    """Register a command whose InputError becomes one stderr line and exit status 2."""

    def decorate(fn: Callable[..., int]) -> Callable[..., None]:
        @functools.wraps(fn)
        def run(*args: Any, **kwargs: Any) -> None:
            try:
                code = fn(*args, **kwargs)
            except InputError as err:
                print(f"error: {err}", file=sys.stderr)
                raise typer.Exit(2) from None
            if code:
                raise typer.Exit(code)

        app.command(name, cls=cls)(run)
        return run

    return decorate
