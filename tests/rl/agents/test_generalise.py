"""One shipped policy flies other drone and customer counts than it was trained on."""

from __future__ import annotations

import json

from rl.agents.files import POLICY_DIR
from rl.agents.policy import load_policy
from rl.agents.scripted import PolicyController
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import ScenarioConfig

BIG = ScenarioConfig("n20", 20, 30, 5, 300, customer_sigma_km=1.2)


def test_paper_s_policy_flies_more_drones_and_customers() -> None:
    path = POLICY_DIR / "paper-s.zip"
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["scenario"] == "paper-s"  # trained with 4 drones and 6 customers only
    pol = load_policy(path)
    ctl = PolicyController(pol)
    m = evaluate_controller(ctl, "paper-m", episodes=2, options=pol.options)
    assert m.drones == 8 and m.customers == 12
    assert m.delivered_pct >= 75.0
    row = evaluate_controller(ctl, BIG, episodes=1, options=pol.options)
    assert row.drones == 20 and row.delivered_pct >= 80.0


def test_mixed_policy_flies_twenty_drones() -> None:
    pol = load_policy(POLICY_DIR / "mixed.zip")
    assert pol.meta["scenario"] == "mixed"  # trained with 4, 6, 8 and 15 drones
    row = evaluate_controller(PolicyController(pol), BIG, episodes=1, options=pol.options)
    assert row.delivered_pct >= 90.0
    assert row.battery_losses <= 1.0


def test_default_policy_is_shipped_with_sidecar() -> None:
    pol = load_policy()
    for key in ("command", "seed", "timesteps", "wall_s", "evaluation"):
        assert key in pol.meta
    assert pol.meta["command"].startswith("planner train ")
    assert pol.meta["evaluation"] and pol.meta["evaluation"][0]["episodes"] == 100
