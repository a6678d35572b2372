"""A comparison proves an upper bound per instance, above every plan, and reuses it."""

from __future__ import annotations

import json
from pathlib import Path

from planner.comparison.runner import compare
from planner.comparison.statistics import summarize
from tests.helpers import ROOT


def test_bounds_are_above_every_plan_and_kept(tmp_path: Path) -> None:
    instances = [str(ROOT / "instances" / "paper-s.json"), str(ROOT / "instances" / "tiny.json")]
    kw = dict(methods=["greedy", "heuristic"], time_limit=1.0, seeds=1, progress=False)
    first = compare(instances, out_dir=tmp_path, report=False, **kw)  # type: ignore[arg-type]
    assert set(first.bounds) == {r["instance"] for r in first.rows}
    for r in first.rows:
        if r["feasible"]:
            assert r["score"] <= first.bounds[r["instance"]] + 1e-9
    cached = json.loads((tmp_path / "bounds.json").read_text())
    assert len(cached) == 2
    again = compare(instances, out_dir=tmp_path, report=True, **kw)  # type: ignore[arg-type]
    assert again.bounds == first.bounds and again.computed == 0
    for s in summarize(again.rows, again.bounds):
        assert s.bound is not None and s.bound <= again.bounds[s.instance] + 1e-12
        assert all(m.gap_bound_pct >= -1e-9 for m in s.methods)
    assert "gap" in (tmp_path / "report.md").read_text().lower()


def test_solution_files_carry_no_wall_clock_figures(tmp_path: Path) -> None:
    instances = [str(ROOT / "instances" / "tiny.json")]
    res = compare(instances, ["greedy"], time_limit=1.0, seeds=1, out_dir=tmp_path,
                  report=False, progress=False, bound_time=0)  # fmt: skip
    assert res.rows[0]["runtime_s"] is not None  # the row keeps the measurement
    text = (tmp_path / res.rows[0]["solution"]).read_text()
    assert '_s"' not in text
