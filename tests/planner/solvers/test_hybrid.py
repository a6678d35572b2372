"""The hybrid OR + RL planner: feasible plans with flown paths, counted fallbacks, balance.

Most tests hand the solver a stand-in :class:`~planner.solvers.hybrid.protocol.StopFlyer`
(a real object of the protocol's shape, no torch); the last ones fly the real policy.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from planner.evaluation.evaluator import evaluate
from planner.io.json_io import load_instance
from planner.model.errors import InputError
from planner.model.instance import Instance, Point
from planner.solvers import BUILTIN, SOLVERS, Entry, solve
from planner.solvers.budget import Budget
from planner.solvers.hybrid.flights import count_fallbacks, shortest_sortie_path
from planner.solvers.hybrid.flying import fly_plan
from planner.solvers.hybrid.protocol import StopFlyer
from planner.solvers.hybrid.solver import HybridParams, _or_stage, solve_hybrid

ROOT = Path(__file__).resolve().parents[3]
FAST: dict[str, Any] = {"or_method": "greedy"}


def _instance(name: str) -> Instance:
    return load_instance(ROOT / "instances" / f"{name}.json")


@dataclass(frozen=True)
class Flown:
    """A flown sortie of the stand-in flyer (the protocol's ``FlownSortie`` shape)."""

    customer: str
    drone: int
    path: tuple[Point, ...] | None
    flight_min: float | None
    success: bool
    start_min: float = math.nan


FlyFn = Callable[[Instance, str, int, list[str], Mapping[str, int] | None], list[Flown]]


@dataclass
class FakeFlyer:
    """A stop flyer that answers with ``fly`` and records every call."""

    fly: FlyFn
    calls: list[dict[str, Any]] = field(default_factory=list)
    warmed: list[int] = field(default_factory=list)
    warm_s: float = 0.0

    def warm_up(self) -> None:
        self.warmed.append(len(self.calls))
        time.sleep(self.warm_s)

    def fly_stop(
        self,
        instance: Instance,
        parking_point_id: str,
        drones: int,
        customer_ids: Sequence[str],
        *,
        assignment: Mapping[str, int] | None,
        seed: int,
        retries: int,
    ) -> list[Flown]:
        customers = list(customer_ids)
        self.calls.append(
            {"pid": parking_point_id, "drones": drones, "customers": customers,
             "assignment": assignment, "seed": seed, "retries": retries}
        )  # fmt: skip
        return self.fly(instance, parking_point_id, drones, customers, assignment)


def _is_a_stop_flyer(flyer: FakeFlyer) -> StopFlyer:
    """mypy checks here that the stand-in has the protocol's shape."""
    return flyer


def _detour(scale: float) -> FlyFn:
    """A fly function that flies the shortest path but states ``scale`` times its time."""

    def fly(
        inst: Instance, pid: str, drones: int, customers: list[str], assignment: Any
    ) -> list[Flown]:
        out = []
        for k, cid in enumerate(customers):
            d = assignment[cid] if assignment else k % drones
            t = min(inst.shortest_flight_min(pid, cid) * scale, inst.drone.max_flight_min)
            out.append(Flown(cid, d, shortest_sortie_path(inst, pid, cid), t, True, float(k)))
        return out

    return fly


def _solve(inst: Instance, flyer: Any, limit: float = 1.0, **params: Any) -> Any:
    return solve_hybrid(inst, time_limit=limit, seed=0, params=FAST | {"policy": flyer} | params)


def test_stand_in_satisfies_the_protocol() -> None:
    assert isinstance(_is_a_stop_flyer(FakeFlyer(_detour(1.0))), StopFlyer)


def test_flown_sorties_replace_shortest_ones() -> None:
    inst = _instance("paper-s")
    flyer = FakeFlyer(_detour(1.05))
    result = _solve(inst, flyer)
    assert result.evaluation.feasible, result.evaluation.violations
    assert result.info["rl_sorties"] + result.info["fallbacks"] == len(inst.customers)
    assert all(s.path is not None for s in result.solution.sorties)
    flown = [s for s in result.solution.sorties if s.extra.get("rl")]
    assert flown and all(s.flight_min is not None for s in flown)
    # the OR schedule's drone map is handed to the flyer and kept; seeds differ per stop
    for call in flyer.calls:
        assert call["assignment"] is not None and set(call["assignment"]) == set(call["customers"])
        assert call["retries"] == 3
    assert len({c["seed"] for c in flyer.calls}) == len(flyer.calls)
    assert (
        result.info["rl_extra_flight_pct"] == pytest.approx(5.0, abs=1e-6)
        or result.info["balance_fallbacks"]
    )
    assert result.claimed_score == evaluate(inst, result.solution).score


def test_kernels_are_built_while_loading() -> None:
    """warm_up runs once, before the first flight, and its time counts as loading."""
    flyer = FakeFlyer(_detour(1.0), warm_s=0.3)
    result = _solve(_instance("paper-s"), flyer, limit=2.0)
    assert flyer.warmed == [0]
    assert flyer.calls
    assert result.info["rl_load_s"] >= 0.3


def test_nothing_is_flown_past_the_time_limit() -> None:
    """Once the limit has passed (here during the warm-up), stops take the shortest paths,
    counted as ``time_limit`` fallbacks, so that the solve ends on time."""
    flyer = FakeFlyer(_detour(1.0), warm_s=0.2)
    res = _solve(_instance("paper-s"), flyer, limit=0.1, rl_retries=5)
    assert not flyer.calls
    assert res.evaluation.feasible
    assert res.info["fallback_reasons"] == {"time_limit": len(res.solution.sorties)}


def test_rule_breaking_flights_fall_back() -> None:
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

    result = _solve(inst, FakeFlyer(fly))
    assert result.evaluation.feasible, result.evaluation.violations
    reasons = result.info["fallback_reasons"]
    assert reasons.get("not_reached", 0) > 0 and reasons.get("endurance", 0) > 0
    assert reasons.get("too_fast", 0) > 0
    # straight paths through a building break the path rule; clear ones are kept
    kept = [s for s in result.solution.sorties if s.extra.get("rl")]
    assert all(inst.geometry.path_incursion(s.path) is None for s in kept if s.path)
    assert result.info["fallbacks"] == sum(reasons.values())
    assert result.solution.extra["hybrid"]["fallbacks"] == result.info["fallbacks"]


def test_flyer_error_is_a_counted_fallback() -> None:
    inst = _instance("paper-s")

    def fly(*_: Any) -> list[Flown]:
        raise RuntimeError("simulator exploded")

    result = _solve(inst, FakeFlyer(fly))
    assert result.info["fallback_reasons"] == {"rl_error": len(inst.customers)}
    assert all("simulator exploded" in s.extra["fallback"] for s in result.solution.sorties)
    assert result.evaluation.feasible


def test_missing_rl_falls_back_everywhere_and_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    inst = _instance("paper-s")
    monkeypatch.setitem(sys.modules, "rl.bridge.flyer", None)  # as if rl were not installed
    with pytest.warns(UserWarning, match="RL policy unavailable"):
        result = solve_hybrid(inst, time_limit=1.0, seed=0, params=FAST)
    assert "rl_error" in result.info and "ModuleNotFoundError" in result.info["rl_error"]
    assert result.info["fallbacks"] == len(inst.customers) and result.info["rl_sorties"] == 0
    assert result.info["fallback_reasons"] == {"rl_unavailable": len(inst.customers)}
    assert result.evaluation.feasible


def test_failed_warm_up_falls_back_everywhere() -> None:
    class Broken(FakeFlyer):
        def warm_up(self) -> None:
            raise OSError("no kernels")

    inst = _instance("paper-s")
    flyer = Broken(_detour(1.0))
    with pytest.warns(UserWarning, match="no kernels"):
        result = _solve(inst, flyer)
    assert not flyer.calls and result.info["rl_error"] == "OSError: no kernels"
    assert result.info["fallbacks"] == len(inst.customers)


def test_balance_broken_by_flying_is_repaired() -> None:
    inst = _instance("paper-m")
    or_plan = _or_stage(inst, 1.0, 0, HybridParams(**FAST))[0].solution
    slow = {s.parking_point for s in or_plan.sorties if s.truck == inst.trucks[0].id}

    def fly(
        inst: Instance, pid: str, drones: int, customers: list[str], assignment: Any
    ) -> list[Flown]:
        return _detour(3.0 if pid in slow else 1.0)(inst, pid, drones, customers, assignment)

    result = _solve(inst, FakeFlyer(fly))
    assert result.info["balance_broken_by_flying"] is True
    assert result.info["balance_repaired"] is True and result.info["balance_fallbacks"] > 0
    assert result.evaluation.feasible
    assert result.info["fallback_reasons"]["balance_repair"] == result.info["balance_fallbacks"]


def test_rl_assign_reports_both_variants() -> None:
    inst = _instance("paper-s")
    flyer = FakeFlyer(_detour(1.1))
    result = _solve(inst, flyer, rl_assign=True)
    info = result.info["assignment"]
    assert info["chosen"] in ("or", "rl") and {"or_score", "rl_score"} <= set(info)
    assert any(c["assignment"] is None for c in flyer.calls)
    assert result.evaluation.feasible


def test_customer_nobody_flew_keeps_the_or_drone() -> None:
    """With the policy choosing drones, an unflown customer comes back as drone -1: its
    fallback must still name a real drone, or the whole variant would be infeasible."""
    inst = _instance("paper-s")
    plan = _or_stage(inst, 1.0, 0, HybridParams(**FAST))[0].solution

    def fly(inst: Instance, pid: str, drones: int, customers: list[str], _: Any) -> list[Flown]:
        flown = _detour(1.0)(inst, pid, drones, customers[1:], None)
        return [Flown(customers[0], -1, (), 0.0, False), *flown]

    flown = fly_plan(inst, plan, FakeFlyer(fly), 0, False, 0, Budget(10.0))
    assert {s.customer for s in flown.sorties} == {s.customer for s in plan.sorties}
    assert all(0 <= s.drone < inst.trucks[0].drones for s in flown.sorties)
    assert count_fallbacks(flown.sorties)["not_reached"] >= 1
    assert "bad_drone" not in {v.code for v in evaluate(inst, flown).violations}


# -- params ------------------------------------------------------------------------------
def test_unknown_param_is_an_input_error_naming_it() -> None:
    inst = _instance("paper-s")
    with pytest.raises(InputError) as err:
        solve_hybrid(inst, time_limit=1.0, params={"rl_retry": 2})
    assert err.value.field == "params.rl_retry" and err.value.id == "hybrid"
    with pytest.raises(InputError, match="rl_retry"):
        solve(inst, "hybrid", time_limit=1.0, params={"rl_retry": 2})


@pytest.mark.parametrize(
    "params",
    [{"or_method": "hybrid"}, {"or_method": "nope"}, {"or_share": 0.0}, {"or_share": 1.5},
     {"rl_retries": -1}, {"rl_retries": "3"}, {"rl_assign": "yes"}],
)  # fmt: skip
def test_bad_param_values_are_input_errors(params: dict[str, Any]) -> None:
    with pytest.raises(InputError):
        solve_hybrid(_instance("paper-s"), time_limit=1.0, params=params)


def test_params_object_passes_through() -> None:
    inst = _instance("paper-s")
    flyer = FakeFlyer(_detour(1.0))
    result = solve_hybrid(inst, time_limit=1.0, params=HybridParams("greedy", policy=flyer))
    assert result.info["or_method"] == "greedy" and flyer.calls


def test_or_share_fixes_the_or_budget() -> None:
    result = _solve(_instance("paper-s"), FakeFlyer(_detour(1.0)), limit=2.0, or_share=0.5)
    assert result.info["or_budget_s"] == pytest.approx(1.0)


def test_unavailable_or_method_is_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    gone = Entry("planner.solvers.not_installed", "solve", "Params")
    monkeypatch.setitem(BUILTIN, "mcts", gone)

    def broken(*_: Any, **__: Any) -> Any:
        raise RuntimeError("heuristic broke")

    monkeypatch.setitem(SOLVERS, "heuristic", broken)
    result, errors = _or_stage(_instance("paper-s"), 1.0, 0, HybridParams())
    assert result.method == "greedy"
    assert errors == ["mcts: not available", "heuristic: RuntimeError: heuristic broke"]


def test_bad_value_names_its_param() -> None:
    with pytest.raises(InputError) as err:
        solve_hybrid(_instance("paper-s"), time_limit=1.0, params={"or_share": 2.0})
    assert err.value.field == "params.or_share"


# -- with the real RL stage ---------------------------------------------------------------
@pytest.mark.parametrize("name", ["paper-s", "paper-m"])
def test_hybrid_with_shipped_policy_is_feasible(name: str) -> None:
    inst = _instance(name)
    result = solve_hybrid(inst, time_limit=60.0, seed=0, params=FAST)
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
        n = len(np.atleast_2d(obs))
        if self.options.continuous:  # the zero velocity command
            return np.zeros((n, 2), dtype=np.float32)
        return np.zeros(n, dtype=np.int64)


def test_hovering_policy_falls_back_on_every_sortie() -> None:
    """A raw policy object as ``policy``: rl.bridge wraps it in a flyer."""
    from rl.sim.config import EnvOptions

    inst = _instance("paper-s")
    for actions in ("continuous", "8dir"):
        hover = HoverPolicy(EnvOptions(actions=actions))  # type: ignore[arg-type]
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


def test_same_seed_gives_a_byte_identical_solution_file() -> None:
    """No wall-clock figure reaches the file: two runs with one seed write the same bytes."""
    from planner.io.json_io import solution_to_dict

    inst = _instance("paper-s")
    params = {"or_method": "heuristic", "or_params": {"max_iterations": 10}}
    texts = [
        json.dumps(
            solution_to_dict(solve_hybrid(inst, time_limit=60, seed=3, params=params).solution)
        )
        for _ in range(2)
    ]
    assert texts[0] == texts[1]
    assert not [k for k in json.loads(texts[0])["hybrid"] if k.endswith("_s")]
