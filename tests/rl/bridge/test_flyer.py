"""The bridge's side of the hybrid seam: PolicyFlyer, load_flyer and rl.fly_stop."""

from __future__ import annotations

import inspect
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rl
from planner.evaluation.evaluator import path_problem
from planner.io.json_io import load_instance
from planner.model.errors import InputError
from planner.model.solution import Sortie
from planner.solvers.greedy import solve_greedy
from planner.solvers.hybrid.protocol import StopFlyer
from rl.agents.files import POLICY_DIR
from rl.bridge import fly_stop as fly_stop_module
from rl.bridge.flyer import PolicyFlyer, load_flyer

ROOT = Path(__file__).resolve().parents[3]


class _Hover:
    """A policy object that never moves."""

    def __init__(self) -> None:
        self.options = rl.EnvOptions(actions="8dir")

    def act(self, obs_batch: np.ndarray, deterministic: bool = True) -> np.ndarray:
        return np.zeros(len(obs_batch), dtype=np.int64)


def _is_a_stop_flyer(flyer: PolicyFlyer) -> StopFlyer:
    """mypy checks here (as in rl/bridge/flyer.py) that PolicyFlyer has the protocol's shape."""
    return flyer


SHIPPED = sorted(POLICY_DIR.glob("*.zip"))


@pytest.fixture(scope="module")
def shipped() -> PolicyFlyer:
    return load_flyer()


def test_the_default_flyer_flies_the_continuous_mixed_policy(shipped: PolicyFlyer) -> None:
    assert shipped.policy.options.continuous
    assert shipped.policy.meta["scenario"] == "mixed"  # type: ignore[attr-defined]


def test_rl_fly_stop_is_the_bridge_function_with_its_real_signature() -> None:
    sig = inspect.signature(rl.fly_stop)
    assert sig == inspect.signature(fly_stop_module.fly_stop)
    assert list(sig.parameters) == [
        "policy", "instance", "parking_point_id", "drones", "customer_ids",
        "assignment", "seed", "retries",
    ]  # fmt: skip
    defaults = {k: p.default for k, p in sig.parameters.items() if p.default is not p.empty}
    assert defaults == {"assignment": None, "seed": 0, "retries": 3}
    assert "fly_stop" in dir(rl)


def test_import_rl_does_not_load_the_bridge() -> None:
    code = "import sys, rl; print('rl.bridge.fly_stop' in sys.modules, 'torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_policy_flyer_satisfies_the_protocol() -> None:
    assert isinstance(_is_a_stop_flyer(PolicyFlyer(_Hover())), StopFlyer)


def test_load_flyer_wraps_a_policy_object_and_rejects_junk(tmp_path: Path) -> None:
    hover = _Hover()
    assert load_flyer(hover).policy is hover
    with pytest.raises(InputError) as err:
        load_flyer(42)
    assert err.value.field == "policy"
    with pytest.raises(InputError, match="does not exist"):
        load_flyer(tmp_path / "nothing.zip")


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_policy_flies_a_paper_s_stop_by_the_rules(path: Path) -> None:
    """Every sortie of a real paper-s stop flown by each shipped policy (its numpy actor,
    as the hybrid flies it) passes the evaluator's own path rule (start/end at the stop,
    through the customer, no obstacle, no faster than the drone)."""
    inst = load_instance(ROOT / "instances" / "paper-s.json")
    plan = solve_greedy(inst, time_limit=5.0, seed=0).solution
    shipped = load_flyer(path)
    shipped.warm_up()
    stops = {(s.truck, s.parking_point) for s in plan.sorties}
    truck_id, pid = max(
        stops, key=lambda k: sum((s.truck, s.parking_point) == k for s in plan.sorties)
    )
    queue = [s for s in plan.sorties if (s.truck, s.parking_point) == (truck_id, pid)]
    drones = inst.trucks[inst.truck_index[truck_id]].drones
    assignment = {s.customer: s.drone for s in queue}
    flown = shipped.fly_stop(
        inst, pid, drones, [s.customer for s in queue], assignment=assignment, seed=0, retries=3
    )
    assert [f.customer for f in flown] == [s.customer for s in queue]
    assert all(f.success for f in flown)
    for f in flown:
        assert f.drone == assignment[f.customer]
        sortie = Sortie(truck_id, f.drone, pid, f.customer, f.flight_min, f.path)
        assert path_problem(inst, sortie, f.flight_min) == ""
        assert f.flight_min <= inst.drone.max_flight_min + 1e-6
