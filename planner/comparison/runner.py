"""Run every method on every instance with the same budget and seeds, and report.

Jobs are ``instance x method x seed``. They run in this process (``workers=1``), in a
:mod:`multiprocessing` pool of ``forkserver`` (or ``spawn``) workers, or through
``ray.util.multiprocessing.Pool`` when a Ray address is given. Only the parent
process writes ``results.csv``: each finished row is appended and flushed at once, so
a batch that is interrupted resumes where it stopped: rows already present (same
instance hash, method, seed and time limit, without an error) are not recomputed.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from planner.comparison.bounds import instance_bounds
from planner.comparison.jobs import Job, execute, file_sha256
from planner.comparison.outcome import Comparison
from planner.comparison.rows import Key, RowLog, csv_text, read_rows, row_key
from planner.io.files import write_json_atomic, write_text_atomic

#: Methods a comparison runs when none are named.
DEFAULT_METHODS = ("greedy", "heuristic", "mip", "mcts", "hybrid", "ortools")


def compare(
    instances: Sequence[str | os.PathLike[str]],
    methods: Sequence[str] = DEFAULT_METHODS,
    *,
    time_limit: float = 10.0,
    seeds: int = 1,
    workers: int = 1,
    out_dir: str | os.PathLike[str],
    ray_address: str | None = None,
    params: Mapping[str, Mapping[str, Any]] | None = None,
    report: bool = True,
    progress: bool = True,
    bound_time: float | None = None,
) -> Comparison:
    """Run ``methods`` on ``instances`` with ``seeds`` seeds each and write the reports.

    Parameters
    ----------
    instances
        Instance files.
    methods
        Registered method names (:data:`planner.solvers.SOLVERS`).
    time_limit
        Seconds per solve; every method gets the same.
    seeds
        Seeds ``0 .. seeds-1`` for every instance and method.
    workers
        Parallel worker processes (1: run in this process).
    out_dir
        Output folder; rows already in its ``results.csv`` are reused.
    ray_address
        Run the jobs on this Ray cluster (``"auto"``, ``"local"``, ``"ray://host:port"``).
    params
        Per-method solver parameters.
    report, progress
        Write ``report.md``/``report.html`` and show a rich progress bar.
    bound_time
        Seconds for :func:`planner.bounds.upper_bound` on each instance (default: the
        solves' ``time_limit``; 0 skips it). Kept in ``bounds.json`` and reused.

    Returns
    -------
    Comparison
        The rows of this comparison and the written files.
    """
    _check_methods(methods)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    parallel = workers > 1 or ray_address is not None
    jobs = _jobs(instances, methods, seeds, time_limit, out, params or {}, parallel)
    csv_path = out / "results.csv"
    done = {row_key(r): r for r in read_rows(csv_path) if not r.get("error")}
    todo = [j for j in jobs if j.key not in done]
    started = time.perf_counter()
    computed = _run_jobs(todo, csv_path, workers, ray_address, progress)
    every = {row_key(r): r for r in read_rows(csv_path)}  # last row per job wins
    write_text_atomic(csv_path, csv_text(every.values()))
    # a reused row names the instance file as given now (same bytes, maybe another path)
    rows = [every[j.key] | {"instance_file": j.instance_file} for j in jobs if j.key in every]
    comparison = Comparison(out, rows, computed=computed, reused=len(jobs) - len(todo))
    comparison.files["csv"] = csv_path
    seconds = time_limit if bound_time is None else bound_time
    if seconds > 0:
        comparison.bounds = instance_bounds(jobs, seconds, out / "bounds.json")
        comparison.files["bounds"] = out / "bounds.json"
    meta = {
        "time_limit": time_limit,
        "seeds": seeds,
        "workers": workers,
        "ray_address": ray_address,
        "methods": list(methods),
        "instances": [str(p) for p in instances],
        "computed": comparison.computed,
        "reused": comparison.reused,
        "wall_s": time.perf_counter() - started,
    }
    write_json_atomic(
        out / "results.json", {"meta": meta, "rows": rows, "bounds": comparison.bounds}
    )
    comparison.files["json"] = out / "results.json"
    if report:
        from planner.comparison.report.write import write_reports

        comparison.files.update(write_reports(comparison, meta))
    return comparison


def _check_methods(methods: Sequence[str]) -> None:
    """Raise :class:`InputError` naming the first method no solver is registered for."""
    from planner.solvers import SOLVERS

    unknown = [m for m in methods if m not in SOLVERS]
    if unknown:
        from planner.model.errors import InputError

        raise InputError(
            f"unknown method (choose from {', '.join(sorted(SOLVERS))})",
            field="methods",
            id=unknown[0],
        )


def _jobs(
    instances: Sequence[str | os.PathLike[str]],
    methods: Sequence[str],
    seeds: int,
    time_limit: float,
    out: Path,
    params: Mapping[str, Mapping[str, Any]],
    parallel: bool,
) -> list[Job]:
    """Every ``instance x method x seed``, in that order (parallel jobs limit their threads)."""
    return [
        Job(
            str(path),
            file_sha256(path),
            m,
            seed,
            float(time_limit),
            str(out),
            dict(params.get(m, {})),
            limit_threads=parallel,
        )
        for path in instances
        for m in methods
        for seed in range(seeds)
    ]


def _run_jobs(
    todo: list[Job], csv_path: Path, workers: int, ray_address: str | None, progress: bool
) -> int:
    """Run ``todo``, appending each row to ``csv_path`` as it finishes; how many ran."""
    log = RowLog(csv_path)
    fresh: set[Key] = set()
    try:
        with _progress(progress, len(todo)) as advance:
            for row in execute(todo, workers, ray_address):
                log.append(row)
                fresh.add(row_key(row))
                advance(f"{row['instance']} {row['method']} s{row['seed']}")
    except Exception as err:
        # Each job catches its own errors (they become error rows), so this is the pool
        # itself failing: a lost Ray worker or node. Every finished row is already on
        # disk, so the same command resumes with the jobs that are missing.
        raise JobsLost(len(fresh), len(todo), csv_path, err) from err
    finally:
        log.close()
    return len(fresh)


class JobsLost(RuntimeError):
    """The worker pool failed part-way (e.g. a Ray worker died); finished rows are kept."""

    def __init__(self, finished: int, total: int, csv_path: Path, cause: BaseException) -> None:
        self.finished, self.total, self.csv_path = finished, total, csv_path
        super().__init__(
            f"the worker pool failed after {finished} of {total} jobs "
            f"({type(cause).__name__}: {cause}); the finished rows are in {csv_path}: "
            "rerun the same command to compute the rest"
        )


class _progress:
    """A rich progress bar over ``total`` jobs (a no-op when disabled)."""

    def __init__(self, enabled: bool, total: int) -> None:
        self.enabled = enabled and total > 0
        self.total = total
        self._bar: Any = None

    def __enter__(self) -> Callable[[str], None]:
        if not self.enabled:
            return lambda _label: None
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._bar = Progress(
            TextColumn("[bold]compare[/]"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            TextColumn("{task.description}"),
            transient=False,
        )
        self._bar.start()
        task = self._bar.add_task("", total=self.total)

        def advance(label: str) -> None:
            self._bar.update(task, advance=1, description=label)

        return advance

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.stop()
