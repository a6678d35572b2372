"""The Table 2 benchmark's bookkeeping: aggregation, tables, figures and the episode recorder.

A tiny synthetic results file stands in for a real run (the real one takes an hour); the
recorder is checked on real scripted episodes against the evaluation row it must add up to.
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _load(name: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def figs() -> ModuleType:
    return _load("rl_figures", ROOT / "tools/rl_figures.py")


@pytest.fixture(scope="module")
def bench(figs: ModuleType) -> ModuleType:
    return _load("bench_table2", ROOT / "benchmarks/bench_table2.py")


def _row(method: str, size: str, reward: float) -> dict[str, Any]:
    return {"method": method, "scenario": size, "average_reward": reward, "delivered_pct": 100.0,
            "collisions_per_episode": 0.5, "battery_losses": 0.0, "flight_ratio": None}  # fmt: skip


def _eval(
    method: str, seed: int | None, size: str, reward: float, variant: str = ""
) -> dict[str, Any]:
    eps = [reward - 1.0, reward, reward + 1.0]
    return {"id": f"eval/{method}-{seed}-{variant}/{size}", "kind": "eval", "method": method,
            "seed": seed, "variant": variant, "size": size, "row": _row(method, size, reward),
            "episode_rewards": eps}  # fmt: skip


def _train(method: str, seed: int, wall: float, variant: str = "") -> dict[str, Any]:
    curve = [{"timesteps": t, "episode_reward": 0.1 * t + seed, "delivered": min(1.0, t / 100)}
             for t in (10, 20, 30)]  # fmt: skip
    evals = [{"scenario": s, "timesteps": t, "average_reward": float(t)}
             for s in ("paper-s", "paper-m") for t in (15, 30)]  # fmt: skip
    return {"id": f"train/{method}-{variant}-{seed}", "kind": "train", "method": method,
            "seed": seed, "variant": variant, "timesteps": 30, "wall_s": wall,
            "peak_rss_mb": 500.0 + seed, "curve": curve, "evaluations": evals}  # fmt: skip


def _data() -> dict[str, Any]:
    jobs: list[dict[str, Any]] = []
    for size, base in (("paper-s", 10.0), ("paper-m", 20.0), ("paper-l", 40.0)):
        jobs += [_eval("scripted", None, size, base), _eval("random", None, size, -base)]
        jobs += [_eval("mappo", s, size, base + s) for s in (0, 1, 2)]
        jobs += [_eval("matd3", s, size, base - 2 * s) for s in (0, 1)]
    jobs += [_train("mappo", s, 10.0 + s) for s in (0, 1, 2)]
    jobs += [_train("matd3", s, 100.0 * (1 + s)) for s in (0, 1)]
    jobs += [_train("mappo", 0, 11.0, "high")]
    jobs += [_eval("mappo", 0, "paper-s", 3.0, "high"), _eval("mappo", 0, "paper-s", 9.0,
                                                              "adjusted")]  # fmt: skip
    return {"meta": {"budget": 30, "high_factor": 10.0, "curve_episodes": 2}, "jobs": jobs}


def test_mean_std_over_seeds(figs: ModuleType) -> None:
    agg = figs.aggregate(_data())
    mean, std, n = agg[("mappo", "paper-m")]["average_reward"]
    assert (mean, n) == (21.0, 3)
    assert std == pytest.approx(1.0)  # sample std of 20, 21, 22
    mean, std, n = agg[("matd3", "paper-l")]["average_reward"]
    assert (mean, n) == (39.0, 2) and std == pytest.approx(math.sqrt(2.0))
    # one value: no std; all-None metric: no mean
    assert math.isnan(agg[("scripted", "paper-s")]["average_reward"][1])
    assert math.isnan(agg[("mappo", "paper-s")]["flight_ratio"][0])
    # Figure 4's variants are not Table 2 rows
    assert agg[("mappo", "paper-s")]["average_reward"][2] == 3


def test_markdown_tables(figs: ModuleType) -> None:
    md = figs.table2_markdown(_data())
    assert "| mappo | 3 | 11.00 ± 1.00 | 21.00 ± 1.00 | 41.00 ± 1.00 |" in md
    assert "| scripted | 1 | 10.00 | 20.00 | 40.00 |" in md
    assert md.index("| mappo |") < md.index("| matd3 |") < md.index("| scripted |")
    assert "**paper-l**" in md and "flight / shortest" in md
    tm = figs.train_markdown(_data())
    assert "| matd3 | 2 | 30 | 150 ± 71 |" in tm
    assert "ippo" not in tm


def test_figures_written(figs: ModuleType, tmp_path: Path) -> None:
    res = tmp_path / "t2.json"
    figs.save_results(res, _data())
    made = figs.make_figures(figs.load_results(res), tmp_path / "img")
    assert [p.name for p in made] == ["fig4-penalty.png", "fig5-boxplots.png", "fig6-curves.png"]
    for p in made:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
    again = figs.make_figures(figs.load_results(res), tmp_path / "img", "-1m")
    assert [p.name for p in again] == [p.name.replace(".png", "-1m.png") for p in made]
    empty: dict[str, Any] = {"meta": {}, "jobs": []}
    assert figs.make_figures(empty, tmp_path / "none") == []


def test_jobs_order_and_skip(bench: ModuleType, tmp_path: Path) -> None:
    import argparse

    args = argparse.Namespace(seeds=[0, 1], methods=["mappo", "matd3"], fig4_seeds=[0])
    ids = [j["id"] for j in bench.jobs(args)]
    assert len(ids) == len(set(ids))
    # every seed-0 job (the shipped policies, Figure 4) before any seed-1 job
    assert max(i for i, j in enumerate(ids) if "-s0" in j) < ids.index("train/mappo-s1")
    assert ids.index("train/mappo-high-s0") < ids.index("eval/mappo-high-s0/paper-s")
    assert "eval/mappo-high-s0/paper-l" not in ids
    data = {"meta": {"budget": 5}, "jobs": []}
    bench.check_budget(data, 5)
    with pytest.raises(SystemExit):
        bench.check_budget(data, 6)


def test_high_penalty_options(bench: ModuleType) -> None:
    base, high = bench.run_options(""), bench.run_options("high")
    assert high.reward.proximity == pytest.approx(10 * base.reward.proximity)
    assert high.reward.collision == pytest.approx(10 * base.reward.collision)
    assert high.reward.delivery_scale == base.reward.delivery_scale
    assert high.actions == base.actions


def test_recorder_adds_up_to_the_row(bench: ModuleType) -> None:
    rec = bench.evaluate("scripted", None, "paper-s", 3)
    assert len(rec["episode_rewards"]) == 3
    assert np.mean(rec["episode_rewards"]) == pytest.approx(rec["row"]["average_reward"], abs=1e-3)
    assert len(set(rec["episode_rewards"])) == 3  # three different seeded layouts
    json.dumps(rec)  # JSON-ready
