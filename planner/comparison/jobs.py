"""Comparison jobs: one solve each, run in this process, a process pool or on Ray.

Workers are started with ``forkserver`` (or ``spawn``): nothing heavy is inherited, and
each worker imports torch only when a job needs it, limited to one thread.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
import re
import sys
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

from planner.comparison.rows import Key, error_row, params_id, result_row


@dataclass(frozen=True)
class Job:
    """One solve: an instance file, a method, a seed and the shared time limit."""

    instance_file: str
    sha256: str
    method: str
    seed: int
    time_limit: float
    out_dir: str
    params: Mapping[str, Any] = field(default_factory=dict)
    limit_threads: bool = False

    @property
    def key(self) -> Key:
        """The job's identity in ``results.csv`` (:func:`planner.comparison.rows.row_key`)."""
        return (self.sha256, self.method, self.seed, float(self.time_limit),
                params_id(self.params))  # fmt: skip


def file_sha256(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def solution_name(
    instance: str,
    method: str,
    seed: int,
    time_limit: float,
    params: Mapping[str, Any] | None = None,
) -> str:
    """File name (under ``solutions/``) of one job's plan; jobs with solver parameters add a
    short hash of them, so that two parameter sets do not share a file."""
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", instance)
    tag = params_id(params)
    suffix = f"__p{hashlib.sha256(tag.encode()).hexdigest()[:8]}" if tag else ""
    return f"{safe}__{method}__s{seed}__t{time_limit:g}{suffix}.json"


@lru_cache(maxsize=16)
def _instance(path: str, sha256: str) -> Any:
    from planner.io.json_io import load_instance

    return load_instance(path)


def init_worker() -> None:
    """Pool initializer: one BLAS/torch thread per worker (torch itself loads lazily)."""
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[var] = "1"
    _limit_torch()


def _limit_torch() -> None:
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def run_job(job: Job) -> dict[str, Any]:
    """Solve one job, save its plan under ``solutions/`` and return its row."""
    from planner.io.json_io import save_solution
    from planner.solvers import solve

    name = Path(job.instance_file).stem
    try:
        instance = _instance(job.instance_file, job.sha256)
        name = instance.name
        result = solve(
            instance, job.method, time_limit=job.time_limit, seed=job.seed, params=job.params
        )
    except Exception as err:
        return error_row(
            instance=name,
            instance_file=job.instance_file,
            sha256=job.sha256,
            method=job.method,
            seed=job.seed,
            time_limit=job.time_limit,
            error=f"{type(err).__name__}: {err}",
            params=job.params,
        )
    finally:
        if job.limit_threads:
            _limit_torch()
    name = solution_name(instance.name, job.method, job.seed, job.time_limit, job.params)
    solution = result.solution
    # no wall-clock figure in the file (the row keeps runtime_s): same seed, same bytes
    extra = dict(solution.extra) | {
        "metrics": result.evaluation.to_dict(),
        "status": result.status.value,
    }
    save_solution(replace(solution, extra=extra), Path(job.out_dir) / "solutions" / name)
    return result_row(
        result,
        instance_file=job.instance_file,
        sha256=job.sha256,
        time_limit=job.time_limit,
        solution=f"solutions/{name}",
        params=job.params,
    )


def execute(jobs: Sequence[Job], workers: int, ray_address: str | None) -> Iterator[dict[str, Any]]:
    """Rows of ``jobs`` as they finish, in-process, in a process pool or through Ray."""
    if not jobs:
        return
    if ray_address is None and workers <= 1:
        for job in jobs:
            yield run_job(job)
        return
    pool: Any
    if ray_address is not None:
        from ray.util.multiprocessing import Pool as RayPool

        pool = RayPool(processes=max(1, workers), initializer=init_worker, ray_address=ray_address)
    else:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        pool = ctx.Pool(processes=workers, initializer=init_worker, maxtasksperchild=8)
    try:
        yield from pool.imap_unordered(run_job, jobs)
    finally:
        pool.terminate()
        pool.join()
