"""The environment benchmark's bookkeeping: each row's ratio to the mpe2 timings around it,
and the median over repeated passes (synthetic rates; timing itself is never tested)."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable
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


def test_an_interleaved_row_is_compared_with_its_own_mpe2_timing() -> None:
    res = {"mpe2_with_s1_core": 100.0, "s1_core": 2500.0,
           "mpe2_with_s1_parallel": 200.0, "s1_parallel": 2200.0,
           "mpe2_with_s2_parallel": None, "s2_parallel": 900.0}  # fmt: skip
    ratio = _bench().ratios(res)
    assert ratio == {"s1_core": pytest.approx(25.0), "s1_parallel": pytest.approx(11.0),
                     "s2_parallel": None}  # fmt: skip


class _Clock:
    """A fake host: each block runs at the rate of the spell it starts in (``spells`` seconds
    of clock each), and each side's own speed is a fixed multiple of that."""

    def __init__(self, spells: list[float]) -> None:
        self.now, self.spells = 0.0, spells
        self.calls: list[str] = []

    def runner(self, name: str, per_second: float) -> Callable[[float], tuple[int, float]]:
        def run(seconds: float) -> tuple[int, float]:
            speed = self.spells[int(self.now) % len(self.spells)]
            self.calls.append(name)
            self.now += seconds
            return round(per_second * speed * seconds), seconds

        return run


def test_paired_blocks_alternate_and_share_the_slow_spells() -> None:
    clock = _Clock([1.0, 0.5])  # the host halves its speed every other second
    row = clock.runner("row", 12_000.0)
    ref = clock.runner("ref", 1_000.0)
    # Blocks as long as the spells: always mpe2 first would give mpe2 every fast spell and
    # the row every slow one (a ratio of 6); alternating, each side gets two of each.
    row_rate, ref_rate = _bench().paired(row, ref, seconds=4.0, block=1.0)
    assert clock.calls == ["ref", "row", "row", "ref"] * 2
    assert row_rate / ref_rate == pytest.approx(12.0)
    assert ref_rate == pytest.approx(750.0)
