"""Proven upper bounds for the instances of a comparison, computed once and kept.

Each instance gets :func:`planner.bounds.upper_bound` with the same seconds as a solve;
the report's ``gap to bound`` then says how far every method is from optimal at most. The
bounds are cached in ``OUT/bounds.json`` by the instance file's SHA-256 and the seconds,
so a resumed comparison does not recompute them.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from planner.comparison.jobs import Job
from planner.io.files import write_json_atomic
from planner.io.json_io import load_instance


def instance_bounds(jobs: Sequence[Job], seconds: float, cache: Path) -> dict[str, float]:
    """The bound of each distinct instance of ``jobs`` (by instance name)."""
    # imported here: planner.bounds loads scipy and numba, which every CLI command would
    # otherwise pay for at start-up (the CLI imports the runner to register `compare`)
    from planner.bounds import upper_bound

    saved: dict[str, dict[str, float | str]] = (
        json.loads(cache.read_text()) if cache.exists() else {}
    )
    out: dict[str, float] = {}
    seen: set[str] = set()
    for job in jobs:
        if job.sha256 in seen:
            continue
        seen.add(job.sha256)
        key = f"{job.sha256}:{seconds:g}"
        if key not in saved:
            instance = load_instance(job.instance_file)
            result = upper_bound(instance, time_limit=seconds)
            saved[key] = {"instance": instance.name, "bound": result.bound, "method": result.method}
            write_json_atomic(cache, saved)
        out[str(saved[key]["instance"])] = float(saved[key]["bound"])
    return out
