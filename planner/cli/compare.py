"""The ``planner compare`` command; :func:`register` adds it to the ``planner`` app."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from planner.model.errors import InputError


def _methods(text: str) -> list[str]:
    methods = [m.strip() for m in text.split(",") if m.strip()]
    if not methods:
        raise InputError("must name at least one method", field="methods")
    return methods


def register(app: typer.Typer) -> None:
    """Add ``compare`` to ``app``."""
    from planner.comparison.runner import DEFAULT_METHODS

    @app.command("compare")
    def compare_command(
        instances: Annotated[list[Path], typer.Argument(help="Instance JSON files.")],
        out: Annotated[Path, typer.Option("--out", "-o", help="Output folder (resumable).")],
        methods: Annotated[
            str, typer.Option("--methods", help="Comma-separated methods.")
        ] = ",".join(DEFAULT_METHODS),
        time_limit: Annotated[
            float, typer.Option("--time-limit", help="Seconds per run, the same for all.")
        ] = 10.0,
        seeds: Annotated[int, typer.Option("--seeds", help="Seeds 0..K-1 per method.")] = 1,
        workers: Annotated[int, typer.Option("--workers", help="Parallel processes.")] = 1,
        ray: Annotated[
            str | None, typer.Option("--ray", help="Ray address (needs the optional ray extra).")
        ] = None,
    ) -> None:
        """Run methods on instances with the same budget and seeds; write results and reports.

        Writes OUT/results.csv, results.json, report.md, report.html (self-contained),
        figures/ and solutions/. Rows already in OUT/results.csv are not recomputed.
        """
        from rich.console import Console

        from planner.comparison.runner import JobsLost, compare
        from planner.comparison.statistics import fmt, fmt_stat, summarize

        try:
            if seeds < 1:
                raise InputError(f"must be >= 1, got {seeds}", field="seeds")
            if workers < 1:
                raise InputError(f"must be >= 1, got {workers}", field="workers")
            if not time_limit > 0:
                raise InputError(f"must be > 0, got {time_limit}", field="time_limit")
            # Every instance is read and validated before any job starts: a bad file is
            # exit 2 now, not an error row after the other jobs have run.
            from planner.io.json_io import load_instance

            for path in instances:
                load_instance(path)
            result = compare(
                [str(p) for p in instances],
                _methods(methods),
                time_limit=time_limit,
                seeds=seeds,
                workers=workers,
                out_dir=out,
                ray_address=ray,
            )
        except InputError as err:
            print(f"error: {err}", file=sys.stderr)
            raise typer.Exit(2) from None
        except JobsLost as err:
            print(f"error: {err}", file=sys.stderr)
            raise typer.Exit(1) from None
        console = Console()
        for s in summarize(result.rows, result.bounds):
            best = s.best_method or "—"
            line = ", ".join(f"{m.method} {fmt_stat(m.metrics['score'])}" for m in s.methods)
            console.print(f"[bold]{s.instance}[/] best [green]{best}[/]: {line}")
            if s.bound is not None:
                console.print(f"  proven upper bound {fmt(s.bound)}")
        console.print(
            f"{result.computed} jobs computed, {result.reused} reused; "
            f"report: {result.files.get('html', out / 'results.csv')}"
        )
