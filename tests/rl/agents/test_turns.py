"""The turn geometry of a ``pointer-turn`` head: built from the options, self-validating, and
its numpy closeness features order the turns by how clear they keep of a neighbour."""

from __future__ import annotations

import numpy as np
import pytest

from rl.agents.numpy_actor import POINTER_TURNS_DEG
from rl.agents.turns import TurnGeometry, neighbour_block, turn_features_np
from rl.sim.config import EnvOptions
from rl.sim.kernels.observations import DRONE_OFFSET_KM
from rl.sim.observations import PER_DRONE, VELOCITY


def test_geometry_is_the_options_lengths_in_offset_units() -> None:
    opt = EnvOptions()
    geo = TurnGeometry.of(opt, 60.0)
    assert geo.m_drones == opt.m_drones
    assert geo.step == pytest.approx(60.0 / 60.0 * opt.dt_min / DRONE_OFFSET_KM)
    assert geo.collision == pytest.approx(opt.reward.collision_km / DRONE_OFFSET_KM)
    assert geo.proximity == pytest.approx(opt.reward.proximity_km / DRONE_OFFSET_KM)
    assert TurnGeometry.from_tuple(geo.as_tuple()) == geo


@pytest.mark.parametrize("bad", [(0, 0.1, 0.05, 0.2), (4, 0.0, 0.05, 0.2), (4, 0.1, -1.0, 0.2)])
def test_geometry_rejects_no_neighbours_and_non_positive_lengths(
    bad: tuple[int, float, float, float],
) -> None:
    with pytest.raises(ValueError):
        TurnGeometry(*bad)


def test_a_turn_away_from_a_neighbour_ahead_scores_clearer() -> None:
    k, geo = 5, TurnGeometry(4, step=0.1, collision=0.05, proximity=0.2)
    obs = np.zeros((1, neighbour_block(k) + PER_DRONE * geo.m_drones), dtype=np.float32)
    obs[0, VELOCITY] = 1.0  # flying east at full speed
    b = neighbour_block(k)
    obs[0, b : b + 3] = [1.0, geo.step + 0.5 * geo.collision, 0.0]  # hovering half a radius
    obs[0, b + 4] = -1.0  # beyond its next step, dead ahead
    feats = turn_features_np(obs, np.array([[1.0, 0.0]], np.float32), k, POINTER_TURNS_DEG, geo)
    closeness = feats[0, :, 2]  # the proximity feature per turn
    order = np.argsort(np.abs(POINTER_TURNS_DEG))  # straight, then 20, 40, 70 degrees
    assert np.all(np.diff(closeness[order][::2]) < 0)  # the wider the turn, the clearer
    assert feats[0, 0, 1] > 0.99 and feats[0, 5, 1] < 0.01  # straight on collides, 70 does not
