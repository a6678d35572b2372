"""``planner solve`` computes a proven upper bound beside the solver (planner/cli/side_bound.py)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from planner.cli.side_bound import SideBound
from planner.io.json_io import load_instance
from planner.solvers import solve
from tests.helpers import ROOT
from tests.helpers import run_planner as run


def test_solve_reports_a_bound_at_least_its_score(tmp_path: Path):
    out = tmp_path / "s.json"
    # a long limit: the bound converges on paper-s in well under a second of CPU and the
    # command returns then, but a busy machine (the tests run two at a time) must not starve it
    res = run("solve", ROOT / "instances/paper-s.json", "-m", "greedy", "--time-limit", "30",
              "--json", "-o", out)  # fmt: skip
    assert res.returncode == 0, res.stderr
    printed = json.loads(res.stdout)
    # greedy has no bound of its own: this one comes from the side process
    assert printed["bound"] is not None
    assert printed["bound"] >= printed["score"] - 1e-9
    assert 0.0 <= printed["gap"] < 0.05
    # the solution file keeps only the solver's own bound (the side one depends on the clock)
    assert json.loads(out.read_text())["bound"] is None


def test_no_bound_leaves_it_out():
    res = run("solve", ROOT / "instances/paper-s.json", "-m", "greedy", "--no-bound", "--json")
    assert res.returncode == 0, res.stderr
    printed = json.loads(res.stdout)
    assert printed["bound"] is None and printed["gap"] is None


def test_side_bound_matches_the_library_bound_and_keeps_its_deadline():
    inst = load_instance(ROOT / "instances/tiny.json")
    started = time.time()
    with SideBound(inst, started + 30.0) as side:
        found = side.collect()
    assert found is not None
    bound, method = found
    assert time.time() - started < 30.0 + 1.0
    best = solve(inst, "mip", time_limit=5.0).score  # proven optimum on tiny
    assert bound >= best - 1e-9
    assert method


def test_side_bound_gives_none_when_its_deadline_has_passed():
    inst = load_instance(ROOT / "instances/tiny.json")
    with SideBound(inst, time.time() - 1.0) as side:
        assert side.collect() is None
