"""The upper bound (``planner.bounds``) is never below a feasible plan's score.

Against the brute-force optimum on random tiny instances (hypothesis over the objective
weights, a short horizon that clips rewards, the balance on and off, free customers and
a time limit that stops the column generation early); against the greedy and heuristic
plans on the bundled instances; the stop levels against every schedule of small stops;
and the ``planner bound`` command. No timing is asserted.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.bounds import upper_bound
from planner.bounds.stops import stop_bound
from planner.io.json_io import load_instance
from planner.model.instance import Objective
from planner.planning.scheduling import schedule_times
from planner.solvers import solve
from tests.helpers import ROOT, all_schedules, brute_force, tiny_instance

INSTANCES = sorted((ROOT / "instances").glob("*.json"))
LAUNCH = "from planner.cli.main import app; from planner.cli.bound import register; " \
    "register(app); app()"  # fmt: skip


def _at_least(bound: float, score: float) -> bool:
    return bound >= score - 1e-9 * max(1.0, abs(score))


weights = st.tuples(
    st.sampled_from([0.0, 1.0, 2.5]),
    st.sampled_from([0.0, 0.02, 0.3]),
    st.sampled_from([0.0, 0.5, 2.0]),
    st.sampled_from([0.0, 0.1]),
)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    w=weights,
    horizon=st.sampled_from([12.0, 20.0, 35.0, 480.0]),
    balance=st.sampled_from([None, 0.0, 0.3]),
    free=st.booleans(),
    two_trucks=st.booleans(),
    limit=st.sampled_from([0.001, 3.0]),
)
def test_bound_at_least_brute_force(
    seed: int,
    w: tuple[float, float, float, float],
    horizon: float,
    balance: float | None,
    free: bool,
    two_trucks: bool,
    limit: float,
) -> None:
    obj = Objective(*w) if any(w) else Objective()
    trucks = (((0.0, 0.0), (0.0, 0.0), 1), ((3.0, 3.0), (0.0, 5.0), 2))
    inst = tiny_instance(
        seed,
        parking=3,
        customers=(1, 3),
        trucks=trucks if two_trucks else trucks[1:],
        objective=obj,
        horizon=horizon,
        balance=balance,
        free_customers=free,
    )
    best, _ = brute_force(inst)
    if best is None:
        return
    res = upper_bound(inst, time_limit=limit)
    assert _at_least(res.bound, best), (res.bound, best, res.details)


@pytest.mark.parametrize("clip_from", [-1e9, 0.0])
@pytest.mark.parametrize("drones", [1, 2, 3])
@pytest.mark.parametrize("seed", range(6))
def test_stop_levels_cover_every_schedule(drones: int, seed: int, clip_from: float) -> None:
    """Each schedule's makespan is in some level whose duration and value are optimistic."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6))
    flight = rng.uniform(0.2, 9.0, n)
    reward = rng.uniform(0.0, 20.0, n)
    h, horizon, w_r, w_d = 1.0, float(rng.choice([8.0, 15.0, 60.0])), 1.0, 0.05
    sb = stop_bound(flight, reward, h, drones, (w_r, w_d), horizon, clip_from, 1.0)
    times = np.linspace(0.0, 2 * horizon, 41)
    values = sb.values(times)
    for queues in all_schedules(n, drones):
        dur, off = schedule_times(flight, h, queues)
        level = int(np.searchsorted(sb.durations, dur + 1e-12, side="right")) - 1
        assert level >= 0, (dur, sb.durations)
        c = times[None, :] + off[:, None]
        true = (w_r * reward[:, None] * np.maximum(0, 1 - c / horizon) - w_d * c).sum(axis=0)
        assert np.all(values[level] >= true - 1e-9), queues


@pytest.mark.parametrize("path", INSTANCES, ids=lambda p: p.stem)
def test_bound_at_least_solver_plans(path: Path) -> None:
    inst = load_instance(path)
    res = upper_bound(inst, time_limit=5.0)
    for method in ("greedy", "heuristic"):
        plan = solve(inst, method, time_limit=2.0, seed=0)
        # The bound drops the time balance, so it covers plans that break only that rule.
        codes = {v.code for v in plan.evaluation.violations}
        assert codes <= {"balance"}, codes
        assert _at_least(res.bound, plan.evaluation.score), (method, res.bound)


def _cli(*args: object) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-c", LAUNCH, "bound", *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_cli_json() -> None:
    res = _cli(ROOT / "instances" / "tiny.json", "--time-limit", "2", "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert isinstance(out["bound"], float)
    assert isinstance(out["method"], str) and out["method"]


@pytest.mark.parametrize("content", ["{not json", '{"schema_version": 1}'])
def test_cli_bad_file(tmp_path: Path, content: str) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    res = _cli(bad)
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr


def test_cli_bad_time_limit() -> None:
    res = _cli(ROOT / "instances" / "tiny.json", "--time-limit", "0")
    assert res.returncode == 2
    assert len([ln for ln in res.stderr.splitlines() if ln.strip()]) == 1
