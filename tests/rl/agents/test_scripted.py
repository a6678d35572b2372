"""Scripted and random baselines, forced assignments, and scenario validation."""

from __future__ import annotations

import numpy as np
import pytest

from planner.model.errors import InputError
from rl.agents.scripted import RandomController, ScriptedController
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import ScenarioConfig, resolve_scenario
from rl.sim.drone_sim import DONE, FLYING
from tests.rl.sim.stops import make_sim


def test_scripted_beats_random_on_paper_s() -> None:
    scripted = evaluate_controller(ScriptedController(), "paper-s", episodes=4)
    rand = evaluate_controller(RandomController(), "paper-s", episodes=4)
    assert scripted.delivered_pct == 100.0
    assert scripted.battery_losses == 0.0
    assert scripted.flight_ratio < 1.15
    assert rand.delivered_pct < scripted.delivered_pct
    assert rand.average_reward < scripted.average_reward


def test_forced_assignment_restricts_who_delivers() -> None:
    sim = make_sim([(0.2, 0.0)], drones=2, assignment=(1,))
    assert sim.status[0] == DONE  # nothing to serve: drone 0 stays home
    sim.status[0], sim.carrying[0] = FLYING, True  # ... unless made to fly
    for _ in range(3):
        sim.step(np.array([4, 0]))  # drone 0 flies over the customer: not its customer
    assert not sim.served[0]
    for _ in range(4):
        sim.step(np.array([0, 4]))
    assert sim.served[0] and sim.served_by[0] == 1


def test_scenario_validation() -> None:
    with pytest.raises(InputError) as err:
        resolve_scenario("paper-xl")
    assert err.value.field == "scenario"
    with pytest.raises(InputError):
        ScenarioConfig("bad", 0, 3, 1, 10)
    with pytest.raises(InputError):
        ScenarioConfig("bad", 2, 3, 1, 10, customers_max=2)
