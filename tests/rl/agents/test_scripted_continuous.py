"""The continuous scripted and random controllers."""

from __future__ import annotations

import numpy as np
import pytest

from rl.agents.scripted import RandomController, ScriptedController
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.drone_sim import DroneSim
from rl.sim.world import make_layout

CONT = EnvOptions(actions="continuous")


@pytest.mark.parametrize("scenario", ["paper-s", "paper-m"])
def test_continuous_scripted_flies_the_shortest_paths(scenario: str) -> None:
    row = evaluate_controller(ScriptedController(), scenario, episodes=10, options=CONT)
    assert row.delivered_pct == 100.0
    assert row.battery_losses == 0.0
    # Flights are counted in whole steps and end within delivery_km / dock_km of the goal,
    # so straight flights measure 0.99-1.00; the 8-direction staircase measures 1.056.
    assert row.flight_ratio <= 1.03
    staircase = evaluate_controller(ScriptedController(), scenario, episodes=10,
                                    options=EnvOptions(actions="8dir"))  # fmt: skip
    assert staircase.flight_ratio > row.flight_ratio + 0.03


def test_continuous_scripted_commands_are_unit_waypoint_directions() -> None:
    sim = DroneSim(make_layout(PAPER_SCENARIOS["paper-m"], np.random.default_rng(0), CONT), CONT)
    ctl = ScriptedController()
    ctl.reset(sim, np.random.default_rng(0))
    for _ in range(30):
        cmd = ctl.actions(sim)
        assert cmd.shape == (sim.n, 2)
        norms = np.hypot(cmd[:, 0], cmd[:, 1])
        assert np.all((np.abs(norms - 1.0) < 1e-9) | (norms == 0.0))
        sim.step(cmd)


def test_random_controller_samples_the_box() -> None:
    sim = DroneSim(make_layout(PAPER_SCENARIOS["paper-s"], np.random.default_rng(0), CONT), CONT)
    ctl = RandomController()
    ctl.reset(sim, np.random.default_rng(1))
    cmd = np.array([ctl.actions(sim) for _ in range(200)])
    assert cmd.shape == (200, 4, 2)
    assert cmd.min() >= -1.0 and cmd.max() <= 1.0
    assert cmd.min() < -0.95 and cmd.max() > 0.95  # the whole box, not a corner
