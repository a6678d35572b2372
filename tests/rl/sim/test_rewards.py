"""Reward accounting on hand-built stops (actions: 0 hover, 1 N, 2 S, 3 W, 4 E)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rl.sim.drone_sim import DONE, FLYING, LOADING, LOST, READY
from tests.helpers import QUIET
from tests.rl.sim.stops import make_sim

E, N, W, HOVER = 4, 1, 3, 0


def test_first_arrival_only_and_redundant_visit() -> None:
    reward = dataclasses.replace(QUIET, redundant_visit=1.0)
    sim = make_sim([(0.3, 0.0)], drones=2, reward=reward, horizon_min=3.0)
    # One launch pad: drone 0 leaves at step 1, drone 1 at step 2.
    r1, _, _ = sim.step(np.array([E, E]))
    assert sim.status.tolist() == [FLYING, READY]
    r2, _, _ = sim.step(np.array([E, E]))
    r3, _, _ = sim.step(np.array([E, E]))
    # Drone 0 arrives at t = 0.3 min: 10 * (1 - 0.3 / 3) = 9.
    assert r3[0] == pytest.approx(9.0)
    assert sim.served_by[0] == 0
    assert not sim.carrying[0] and sim.carrying[1]
    r4, _, _ = sim.step(np.array([HOVER, E]))
    # Drone 1 reaches the served customer: no reward, one redundant-visit penalty.
    assert r4[1] == pytest.approx(-1.0)
    assert sim.stats.redundant == 1
    assert sim.stats.delivered == 1
    assert r1.sum() == 0.0 and r2.sum() == 0.0


def test_delivery_reward_decays_with_time() -> None:
    early = make_sim([(0.2, 0.0)], horizon_min=2.0)
    late = make_sim([(0.2, 0.0)], horizon_min=2.0)
    got_early = sum(early.step(np.array([E]))[0][0] for _ in range(2))
    for _ in range(5):
        late.step(np.array([HOVER]))
    got_late = sum(late.step(np.array([E]))[0][0] for _ in range(2))
    assert got_early == pytest.approx(10.0 * (1 - 0.2 / 2.0))
    assert got_late == pytest.approx(10.0 * (1 - 0.7 / 2.0))
    # Past the horizon a delivery pays nothing (never negative).
    never = make_sim([(0.2, 0.0)], horizon_min=0.5)
    for _ in range(8):
        never.step(np.array([HOVER]))
    assert sum(never.step(np.array([E]))[0][0] for _ in range(2)) == 0.0
    assert never.stats.delivered == 1


def test_collision_penalised_once_per_contact() -> None:
    reward = dataclasses.replace(QUIET, collision=2.0)
    sim = make_sim([(3.0, 3.0)], drones=2, reward=reward)
    sim.status[:] = FLYING
    sim.carrying[:] = True
    sim.pos[:] = [[1.0, 0.0], [1.0, 0.1]]
    r, _, _ = sim.step(np.array([N, HOVER]))
    assert r.tolist() == pytest.approx([-2.0, -2.0])
    assert sim.stats.collisions == 1
    r, _, _ = sim.step(np.array([HOVER, HOVER]))  # still in contact: not a new collision
    assert r.tolist() == pytest.approx([0.0, 0.0])
    assert sim.stats.collisions == 1


def test_proximity_penalty() -> None:
    reward = dataclasses.replace(QUIET, proximity=0.3)
    sim = make_sim([(3.0, 3.0)], drones=2, reward=reward)
    sim.status[:] = FLYING
    sim.pos[:] = [[1.0, 0.0], [1.04, 0.0]]
    r, _, _ = sim.step(np.array([HOVER, HOVER]))
    assert r.tolist() == pytest.approx([-0.3, -0.3])
    sim.pos[:] = [[1.0, 0.0], [1.5, 0.0]]
    r, _, _ = sim.step(np.array([HOVER, HOVER]))
    assert r.tolist() == pytest.approx([0.0, 0.0])


def test_obstacle_blocks_move_and_penalises() -> None:
    box = ((0.55, -0.2), (0.8, -0.2), (0.8, 0.2), (0.55, 0.2))
    reward = dataclasses.replace(QUIET, obstacle=0.7)
    sim = make_sim([(1.0, 0.0)], obstacles=(box,), reward=reward)
    sim.status[0] = FLYING
    sim.carrying[0] = True
    sim.pos[0] = [0.5, 0.0]
    sim.refresh()
    mask = sim.move_ok[0]
    assert not mask[E] and mask[W] and mask[HOVER]
    r, _, _ = sim.step(np.array([E]))
    assert r[0] == pytest.approx(-0.7)
    assert sim.pos[0].tolist() == [0.5, 0.0]
    assert sim.stats.blocked == 1
    r, _, _ = sim.step(np.array([W]))
    assert r[0] == 0.0
    assert sim.pos[0].tolist() == pytest.approx([0.4, 0.0])


def test_battery_loss_away_from_truck() -> None:
    reward = dataclasses.replace(QUIET, battery_loss=10.0)
    sim = make_sim([(2.0, 0.0)], reward=reward, max_flight_min=0.3)
    rewards = [sim.step(np.array([E]))[0][0] for _ in range(3)]
    assert sim.status[0] == LOST
    assert rewards == pytest.approx([0.0, 0.0, -10.0])
    assert sim.stats.battery_losses == 1
    _, terminated, _ = sim.step(np.array([E]))
    assert terminated
    assert sim.pos[0].tolist() == pytest.approx([0.3, 0.0])


def test_parcel_reload_cycle() -> None:
    # A at (0.2, 0), B at (0.1, -0.1); handling 0.2 min = 2 steps; battery 1 min = 10 steps.
    se, sw, nw = 7, 8, 6
    sim = make_sim([(0.2, 0.0), (0.1, -0.1)], handling_min=0.2, max_flight_min=1.0)
    assert sim.status[0] == LOADING
    sim.step(np.array([E]))
    sim.step(np.array([E]))
    assert sim.status[0] == READY and sim.carrying[0]
    sim.step(np.array([E]))
    sim.step(np.array([E]))
    assert sim.served.tolist() == [True, False] and not sim.carrying[0]
    # Empty, it passes right over B without delivering, then docks at the truck.
    sim.step(np.array([sw]))
    assert np.hypot(*(sim.pos[0] - [0.1, -0.1])) < 0.06 and not sim.served[1]
    battery_before = sim.battery[0]
    sim.step(np.array([nw]))
    assert sim.status[0] == LOADING and sim.pos[0].tolist() == [0.0, 0.0]
    sim.step(np.array([N]))  # actions are ignored while handling
    assert sim.pos[0].tolist() == [0.0, 0.0]
    sim.step(np.array([N]))
    assert sim.status[0] == READY and sim.carrying[0]
    assert sim.battery[0] == sim.battery_steps > battery_before
    sim.step(np.array([se]))
    assert sim.served.all() and sim.served_by.tolist() == [0, 0]
    _, terminated, _ = sim.step(np.array([nw]))
    assert terminated and sim.status[0] == DONE
    assert len(sim.stats.sorties) == 2 and all(s.returned for s in sim.stats.sorties)
    assert [s.customer for s in sim.stats.sorties] == [0, 1]


def test_approach_shaping_rewards_progress() -> None:
    reward = dataclasses.replace(QUIET, approach_per_km=1.0)
    sim = make_sim([(1.0, 0.0)], reward=reward)
    r_toward = sim.step(np.array([E]))[0][0]
    r_away = sim.step(np.array([W]))[0][0]
    assert r_toward == pytest.approx(0.1)
    assert r_away == pytest.approx(-0.1)


def test_truncation_penalises_unreturned_drones() -> None:
    reward = dataclasses.replace(QUIET, unreturned=5.0)
    sim = make_sim([(2.0, 0.0)], reward=reward, max_steps=3)
    out = [sim.step(np.array([E])) for _ in range(3)]
    assert [o[2] for o in out] == [False, False, True]
    assert out[-1][0][0] == pytest.approx(-5.0)
