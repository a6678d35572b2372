"""The shipped policies fly other drone and customer counts than they were trained on."""

from __future__ import annotations

from rl.agents.files import POLICY_DIR
from rl.agents.policy import load_policy
from rl.agents.scripted import PolicyController
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import ScenarioConfig

BIG = ScenarioConfig("n20", 20, 30, 5, 300, customer_sigma_km=1.2)


def test_mixed_policy_flies_twenty_drones_straight() -> None:
    pol = load_policy(POLICY_DIR / "mixed.zip")
    assert pol.meta["scenario"] == "mixed"  # trained with 4, 6, 8 and 15 drones
    assert pol.options.continuous and pol.policy.continuous
    row = evaluate_controller(PolicyController(pol), BIG, episodes=1, options=pol.options)
    assert row.drones == 20 and row.delivered_pct >= 90.0
    assert row.battery_losses <= 1.0


def test_discrete_policy_still_loads_and_flies() -> None:
    """The 8-direction policy the continuous one replaced is kept for the reproduction."""
    pol = load_policy(POLICY_DIR / "mixed-8dir.zip")
    assert pol.options.actions == "8dir" and not pol.policy.continuous
    row = evaluate_controller(PolicyController(pol), "paper-m", episodes=2, options=pol.options)
    assert row.drones == 8 and row.delivered_pct >= 90.0


def test_default_policy_is_shipped_with_sidecar() -> None:
    pol = load_policy()
    for key in ("command", "seed", "timesteps", "wall_s", "evaluation"):
        assert key in pol.meta
    assert pol.meta["command"].startswith("planner train ")
    assert pol.options.continuous
    assert {row["scenario"] for row in pol.meta["evaluation"]} == {"paper-s", "paper-m", "paper-l"}
    assert all(row["episodes"] == 100 for row in pol.meta["evaluation"])
