"""The hybrid OR + RL planner: feasible plans with flown paths, counted fallbacks, balance."""

from __future__ import annotations

import importlib.util
import sys
import time
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from planner.evaluation.evaluator import evaluate
from planner.io.json_io import load_instance
from planner.model.instance import Instance
from planner.solvers.hybrid.flights import shortest_sortie_path
from planner.solvers.hybrid.solver import _or_stage, solve_hybrid

ROOT = Path(__file__).resolve().parents[3]
FAST = {"or_method": "greedy"}


def _instance(name: str) -> Instance:
    return load_instance(ROOT / "instances" / f"{name}.json")


@dataclass
class Flown:
    customer: str
    drone: int
    path: tuple[tuple[float, float], ...] | None
    flight_min: float | None
    success: bool


def _fake_rl(monkeypatch: pytest.MonkeyPatch, fly: Any) -> list[dict[str, Any]]:
    """Install a stand-in ``rl`` module whose fly_stop is ``fly``; returns the calls."""
    calls: list[dict[str, Any]] = []
    mod = types.ModuleType("rl")

    def fly_stop(
        policy: Any,
        instance: Instance,
        pid: str,
        drones: int,
        customers: list[str],
        assignment: dict[str, int] | None = None,
        seed: int = 0,
        **kw: Any,
    ) -> list[Flown]:
        calls.append(
            {"pid": pid, "drones": drones, "customers": list(customers), "assignment": assignment}
        )
        return fly(instance, pid, drones, customers, assignment)

    mod.fly_stop = fly_stop  # type: ignore[attr-defined]
    mod.load_policy = lambda path=None: object()  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "rl", mod)
    return calls


def _detour(scale: float) -> Any:
    """A fly function that flies the shortest path but states ``scale`` times its time."""

    def fly(
        inst: Instance, pid: str, drones: int, customers: list[str], assignment: Any
    ) -> list[Flown]:
        out = []
        for k, cid in enumerate(customers):
            d = assignment[cid] if assignment else k % drones
            t = min(inst.shortest_flight_min(pid, cid) * scale, inst.drone.max_flight_min)
            out.append(Flown(cid, d, shortest_sortie_path(inst, pid, cid), t, True))
        return out

    return fly


def test_flown_sorties_replace_shortest_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    inst = _instance("paper-s")
    calls = _fake_rl(monkeypatch, _detour(1.05))
    result = solve_hybrid(inst, time_limit=1.0, seed=0, params=FAST)
    assert result.evaluation.feasible, result.evaluation.violations
    assert result.info["rl_sorties"] + result.info["fallbacks"] == len(inst.customers)
    assert all(s.path is not None for s in result.solution.sorties)
    flown = [s for s in result.solution.sorties if s.extra.get("rl")]
    assert flown and all(s.flight_min is not None for s in flown)
    # the OR schedule's drone map is handed to the policy and kept
    for call in calls:
        assert call["assignment"] is not None and set(call["assignment"]) == set(call["customers"])
    assert (
        result.info["rl_extra_flight_pct"] == pytest.approx(5.0, abs=1e-6)
        or result.info["balance_fallbacks"]
    )
    assert result.claimed_score == evaluate(inst, result.solution).score


def test_kernels_are_built_while_loading(monkeypatch: pytest.MonkeyPatch) -> None:
    """rl.warm_up runs once, before the first flight, and its time counts as loading."""
    inst = _instance("paper-s")
    calls = _fake_rl(monkeypatch, _detour(1.0))
    warmed: list[int] = []

    def warm_up(options: Any = None) -> None:
        warmed.append(len(calls))
        time.sleep(0.3)

    sys.modules["rl"].warm_up = warm_up  # type: ignore[attr-defined]
    result = solve_hybrid(inst, time_limit=2.0, seed=0, params=FAST)
    assert warmed == [0]
    assert calls
    assert result.info["rl_load_s"] >= 0.3


def test_rule_breaking_flights_fall_back(monkeypatch: pytest.MonkeyPatch) -> None:
    """Unreached, over-endurance, straight-through-a-building and too-fast flights all fall back."""
    inst = _instance("paper-s")

    def fly(
        inst: Instance, pid: str, drones: int, customers: list[str], assignment: Any
    ) -> list[Flown]:
        p = inst.parking_points[inst.parking_index[pid]].xy
        out = []
        for k, cid in enumerate(customers):
            c = inst.customers[inst.customer_index[cid]].xy
            short = inst.shortest_flight_min(pid, cid)
            straight = (p, c, p)
            kind = k % 4
            if kind == 0:
                out.append(Flown(cid, assignment[cid], None, None, False))
            elif kind == 1:
                out.append(
                    Flown(cid, assignment[cid], straight, inst.drone.max_flight_min + 1, True)
                )
            elif kind == 2:
                out.append(Flown(cid, assignment[cid], straight, 0.5 * short, True))
            else:
                out.append(Flown(cid, assignment[cid], straight, short + 0.1, True))
        return out

    _fake_rl(monkeypatch, fly)
    result = solve_hybrid(inst, time_limit=1.0, seed=0, params=FAST)
    assert result.evaluation.feasible, result.evaluation.violations
    reasons = result.info["fallback_reasons"]
    assert reasons.get("not_reached", 0) > 0 and reasons.get("endurance", 0) > 0
    assert reasons.get("too_fast", 0) > 0
    # straight paths through a building break the path rule; clear ones are kept
    kept = [s for s in result.solution.sorties if s.extra.get("rl")]
    assert all(inst.geometry.path_incursion(s.path) is None for s in kept if s.path)
    assert result.info["fallbacks"] == sum(reasons.values())
    assert result.solution.extra["hybrid"]["fallbacks"] == result.info["fallbacks"]


def test_missing_rl_falls_back_everywhere_and_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    inst = _instance("paper-s")
    mod = types.ModuleType("rl")  # no load_policy, no fly_stop
    monkeypatch.setitem(sys.modules, "rl", mod)
    with pytest.warns(UserWarning, match="RL policy unavailable"):
        result = solve_hybrid(inst, time_limit=1.0, seed=0, params=FAST)
    assert "rl_error" in result.info
    assert result.info["fallbacks"] == len(inst.customers) and result.info["rl_sorties"] == 0
    assert result.evaluation.feasible


def test_balance_broken_by_flying_is_repaired(monkeypatch: pytest.MonkeyPatch) -> None:
    inst = _instance("paper-m")
    or_plan = _or_stage(inst, 1.0, 0, FAST)[0].solution
    slow = {s.parking_point for s in or_plan.sorties if s.truck == inst.trucks[0].id}

    def fly(
        inst: Instance, pid: str, drones: int, customers: list[str], assignment: Any
    ) -> list[Flown]:
        return _detour(3.0 if pid in slow else 1.0)(inst, pid, drones, customers, assignment)

    _fake_rl(monkeypatch, fly)
    result = solve_hybrid(inst, time_limit=1.0, seed=0, params=FAST)
    assert result.info["balance_broken_by_flying"] is True
    assert result.info["balance_repaired"] is True and result.info["balance_fallbacks"] > 0
    assert result.evaluation.feasible
    assert result.info["fallback_reasons"]["balance_repair"] == result.info["balance_fallbacks"]


def test_rl_assign_reports_both_variants(monkeypatch: pytest.MonkeyPatch) -> None:
    inst = _instance("paper-s")
    calls = _fake_rl(monkeypatch, _detour(1.1))
    result = solve_hybrid(inst, time_limit=1.0, seed=0, params=FAST | {"rl_assign": True})
    info = result.info["assignment"]
    assert info["chosen"] in ("or", "rl") and {"or_score", "rl_score"} <= set(info)
    assert any(c["assignment"] is None for c in calls)
    assert result.evaluation.feasible


# -- with the real RL stage ---------------------------------------------------------------
def _real_policy() -> Any:
    if (
        importlib.util.find_spec("rl.bridge.fly_stop") is None
        or importlib.util.find_spec("rl.agents.policy") is None
    ):
        pytest.skip("rl.bridge.fly_stop / rl.agents.policy not available yet")
    import rl

    try:
        return rl.load_policy()
    except Exception as err:  # no shipped policy yet
        pytest.skip(f"no shipped RL policy: {err}")


@pytest.mark.parametrize("name", ["paper-s", "paper-m"])
def test_hybrid_with_shipped_policy_is_feasible(name: str) -> None:
    _real_policy()
    inst = _instance(name)
    result = solve_hybrid(inst, time_limit=2.0, seed=0, params=FAST)
    ev = evaluate(inst, result.solution)
    assert ev.feasible, ev.violations
    assert all(s.path is not None and len(s.path) >= 2 for s in result.solution.sorties)
    assert result.info["rl_sorties"] + result.info["fallbacks"] == len(inst.customers)
    assert result.info["rl_sorties"] >= 0.9 * len(inst.customers)  # the policy really flies
    for s in result.solution.sorties:
        if s.extra.get("rl"):
            assert s.flight_min is not None and s.flight_min <= inst.drone.max_flight_min + 1e-6


class HoverPolicy:
    """A policy that never moves: every drone hovers at the truck."""

    def __init__(self, options: Any) -> None:
        self.options = options  # the environment settings fly_stop simulates with

    def act(self, obs: Any, deterministic: bool = True, **_: Any) -> np.ndarray:
        return np.zeros(len(np.atleast_2d(obs)), dtype=np.int64)


def test_hovering_policy_falls_back_on_every_sortie() -> None:
    if importlib.util.find_spec("rl.bridge.fly_stop") is None:
        pytest.skip("rl.bridge.fly_stop not available yet")
    from rl.sim.config import EnvOptions

    hover = HoverPolicy(EnvOptions())
    inst = _instance("paper-s")
    result = solve_hybrid(
        inst, time_limit=1.0, seed=0, params=FAST | {"policy": hover, "rl_retries": 0}
    )
    assert result.info["fallbacks"] == len(inst.customers)
    assert result.info["rl_sorties"] == 0
    assert result.evaluation.feasible
    assert all(s.extra.get("fallback") for s in result.solution.sorties)


@pytest.fixture(scope="module")
def barely_trained(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A policy trained for a few thousand steps: it flies, often badly."""
    if (
        importlib.util.find_spec("rl.training.train") is None
        or importlib.util.find_spec("rl.bridge.fly_stop") is None
    ):
        pytest.skip("rl.training.train / rl.bridge.fly_stop not available yet")
    from rl.training.train import TrainConfig, train

    out = tmp_path_factory.mktemp("policy")
    cfg = TrainConfig(timesteps=2048, out=str(out), eval_every=10**9, eval_episodes=1,
                      final_eval_episodes=1, checkpoint_every=10**9, progress_bar=False,
                      tensorboard=False)  # fmt: skip
    return str(train(cfg).policy_path)


def test_real_flights_are_kept_or_counted(barely_trained: str) -> None:
    inst = _instance("paper-s")
    params = FAST | {"policy": barely_trained, "rl_retries": 0}
    result = solve_hybrid(inst, time_limit=1.0, seed=0, params=params)
    assert result.evaluation.feasible, result.evaluation.violations
    assert result.info["rl_sorties"] + result.info["fallbacks"] == len(inst.customers)
    for s in result.solution.sorties:
        assert s.path is not None and len(s.path) >= 2
        assert bool(s.extra.get("rl")) != bool(s.extra.get("fallback"))
        if s.extra.get("rl"):
            assert s.flight_min is not None
            assert s.flight_min >= inst.shortest_flight_min(s.parking_point, s.customer) - 1e-6
