"""``compare(..., ray_address="local")`` on a local Ray instance gives the in-process rows.

CI installs the ``ray`` extra (``.ci/run``), so this runs there; elsewhere it skips when
ray is not installed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from planner.comparison.runner import compare
from tests.helpers import ROOT

#: Row fields that depend on the run, not on the plan (a time-bounded search fits more or
#: fewer iterations into the same second on a busier worker).
CLOCK_FIELDS = ("iterations", "worker", "pid", "host")


def _plan_fields(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    keep = [{k: v for k, v in r.items() if k not in CLOCK_FIELDS and not k.endswith("_s")}
            for r in rows]  # fmt: skip
    return sorted(keep, key=lambda r: (r["instance"], r["method"], r["seed"]))


def test_ray_runs_like_one_process_and_survives_a_lost_worker(tmp_path: Path) -> None:
    """One test, so that the two Ray clusters never run at once (pytest-xdist would put
    two tests on two workers, and the killer below could hit the other's worker)."""
    pytest.importorskip("ray")
    _rows_equal_in_process_rows(tmp_path / "equal")
    _lost_worker_keeps_rows_and_rerun_resumes(tmp_path / "lost")


def _rows_equal_in_process_rows(tmp_path: Path) -> None:
    instances = [str(ROOT / "instances" / "tiny.json"), str(ROOT / "tests" / "data" / "base.json")]
    kwargs: dict[str, Any] = dict(
        methods=["greedy", "heuristic"], time_limit=1.0, seeds=2, progress=False, report=False
    )
    local = compare(instances, out_dir=tmp_path / "one", workers=1, **kwargs)
    import ray

    try:
        distributed = compare(instances, out_dir=tmp_path / "ray", ray_address="local", **kwargs)
    finally:
        ray.shutdown()
    assert distributed.computed == local.computed == 8
    assert all(r.get("error") in (None, "") for r in distributed.rows), distributed.rows
    assert _plan_fields(distributed.rows) == _plan_fields(local.rows)


def _lost_worker_keeps_rows_and_rerun_resumes(tmp_path: Path) -> None:
    """Kill one Ray worker once a row is on disk: compare raises JobsLost naming what
    finished; the same call again computes only the jobs that are missing."""
    import os
    import signal
    import subprocess
    import threading
    import time

    import ray

    from planner.comparison.runner import JobsLost

    out = tmp_path / "cmp"
    instances = [str(ROOT / "instances" / "paper-m.json")]
    kwargs: dict[str, Any] = dict(
        methods=["heuristic"], time_limit=3.0, seeds=6, progress=False, report=False
    )

    def kill_one_worker_after_the_first_row() -> None:
        csv = out / "results.csv"
        end = time.monotonic() + 120
        while time.monotonic() < end:
            if csv.exists() and len(csv.read_text().splitlines()) >= 2:
                pids = subprocess.run(
                    ["pgrep", "-f", "ray::PoolActor"], capture_output=True, text=True
                ).stdout.split()
                if pids:
                    os.kill(int(pids[0]), signal.SIGKILL)
                    return
            time.sleep(0.2)

    killer = threading.Thread(target=kill_one_worker_after_the_first_row, daemon=True)
    killer.start()
    try:
        with pytest.raises(JobsLost) as lost:
            compare(instances, out_dir=out, ray_address="local", workers=2, **kwargs)
    finally:
        ray.shutdown()
        killer.join(timeout=5)
    finished = lost.value.finished
    assert 1 <= finished < 6
    again = compare(instances, out_dir=out, workers=1, **kwargs)
    assert again.reused == finished and again.computed == 6 - finished
    assert len(again.rows) == 6 and all(not r.get("error") for r in again.rows)
