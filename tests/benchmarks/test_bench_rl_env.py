"""The environment benchmark's bookkeeping: each row's ratio to the mpe2 timings around it,
and the median over repeated passes (synthetic rates; timing itself is never tested)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location(
        "bench_rl_env", ROOT / "benchmarks" / "bench_rl_env.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_rl_env"] = mod
    spec.loader.exec_module(mod)
    return mod


def _run(mpe2: tuple[float, float, float], a: float, b: float) -> dict[str, float | None]:
    """One pass: scenario ``s1`` (one row) between two mpe2 timings, then ``s2``."""
    return {"mpe2_before_s1": mpe2[0], "s1_parallel": a, "mpe2_before_s2": mpe2[1],
            "s2_parallel": b, "mpe2_after_all": mpe2[2]}  # fmt: skip


def test_each_row_is_compared_with_the_mpe2_timings_around_it() -> None:
    ratio = _bench().ratios(_run((100.0, 300.0, 500.0), 2000.0, 8000.0))
    assert ratio == {"s1_parallel": pytest.approx(10.0), "s2_parallel": pytest.approx(20.0)}


def test_the_summary_is_the_median_and_range_over_passes() -> None:
    bench = _bench()
    runs = [
        _run((100.0, 100.0, 100.0), 1200.0, 900.0),
        _run((100.0, 100.0, 100.0), 800.0, 1500.0),  # one slow spell of our env ...
        _run((200.0, 200.0, 200.0), 2200.0, 2400.0),  # ... and one of mpe2's
    ]
    summary = bench.summarise(runs)
    assert summary["s1_parallel"] == pytest.approx((11.0, 8.0, 12.0))
    assert summary["s2_parallel"] == pytest.approx((12.0, 9.0, 15.0))
    missing = [_run((100.0, 100.0, 100.0), 1000.0, 1000.0), {**runs[0], "mpe2_before_s1": None}]
    assert bench.summarise(missing)["s1_parallel"] == pytest.approx((10.0, 10.0, 10.0))
