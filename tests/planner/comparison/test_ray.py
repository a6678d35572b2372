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


def test_local_ray_rows_equal_in_process_rows(tmp_path: Path) -> None:
    pytest.importorskip("ray")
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
