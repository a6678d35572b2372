"""The pointer heads: a confident head flies the option's waypoint direction exactly, turned
by exactly the named turn; the numpy mirror agrees."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch as th

from rl.agents.heads import head_size, pointer_mean, pointer_parts, turn_features
from rl.agents.numpy_actor import HEADING_SOFTNESS, POINTER_TURNS_DEG, pointer_mean_np
from rl.agents.turns import TurnGeometry, neighbour_block, turn_features_np
from rl.sim.observations import CARRYING, PER_CUSTOMER, PER_DRONE, SELF, TRUCK, VELOCITY


def test_a_confident_pointer_head_flies_the_waypoint_direction_exactly() -> None:
    k = 3
    obs = th.zeros(3, SELF + TRUCK + PER_CUSTOMER * k)
    obs[:, CARRYING] = 1.0  # customers are options only while carrying a parcel
    obs[:, SELF : SELF + 2] = th.tensor([0.6, -0.8])  # the truck's waypoint direction
    slot1 = SELF + TRUCK + PER_CUSTOMER
    obs[:, slot1], obs[:, slot1 + 1 : slot1 + 3] = 1.0, th.tensor([0.0, 1.0])  # present
    obs[:, SELF + TRUCK + 1 : SELF + TRUCK + 3] = th.tensor([1.0, 0.0])  # slot 0, absent
    head = th.zeros(3, 2 + k + 2)
    head[0, 1] = 50.0  # the truck
    head[1, 3] = 50.0  # customer slot 1
    head[2, 2] = 50.0  # slot 0 is absent: masked, so hover / truck / slot 1 share it
    mean = pointer_mean(head, obs, k)
    assert th.allclose(mean[0], th.tensor([0.6, -0.8]), atol=3e-4)  # full speed, to 2e-4
    assert th.allclose(mean[1], th.tensor([0.0, 1.0]), atol=3e-4)
    # a third on hover: two thirds of full speed, along the other two options' mean heading
    heading = th.tensor([0.6, 0.2]) / 3
    soft = math.sqrt(float(heading.norm()) ** 2 + HEADING_SOFTNESS**2)
    assert th.allclose(mean[2], 2 / 3 * heading / soft, atol=1e-6)
    empty = obs.clone()
    empty[:, CARRYING] = 0.0  # no parcel: slot 1 is masked, hover and truck share the weight
    assert th.allclose(pointer_mean(head, empty, k)[1], pointer_mean(head, empty, k)[2])
    head[:, -2:] = th.tensor([0.1, 0.2])  # the residual turns the heading
    turned = th.tensor([0.7, -0.6]) / math.hypot(0.7, -0.6)
    assert th.allclose(pointer_mean(head, obs, k)[0], turned, atol=3e-4)


def test_a_confident_turn_head_flies_the_named_turn_and_numpy_agrees() -> None:
    k, turns = 3, POINTER_TURNS_DEG
    obs = th.zeros(len(turns), SELF + TRUCK + PER_CUSTOMER * k)
    obs[:, SELF : SELF + 2] = th.tensor([0.6, -0.8])  # the truck's waypoint direction
    head = th.zeros(len(turns), head_size(k, turns))
    head[:, 1] = 50.0  # every row flies to the truck ...
    for row in range(len(turns)):
        head[row, 2 + k + row] = 50.0  # ... turned by turn ``row``
    mean = pointer_mean(head, obs, k, turns)
    for row, deg in enumerate(turns):
        a = math.radians(deg)
        want = th.tensor(
            [math.cos(a) * 0.6 + math.sin(a) * 0.8, math.sin(a) * 0.6 - math.cos(a) * 0.8]
        )
        assert th.allclose(mean[row], want, atol=3e-4), (deg, mean[row], want)
    # without turn scores it is the plain pointer head over the same leading outputs
    plain = th.cat([head[:, : 2 + k], head[:, -2:]], dim=1)
    assert th.allclose(pointer_mean(plain, obs, k)[0], mean[0], atol=1e-6)
    soft = th.randn(16, head_size(k, turns), generator=th.Generator().manual_seed(0))
    x = obs[:1].repeat(16, 1)
    np.testing.assert_allclose(pointer_mean_np(soft.numpy(), x.numpy(), k, turns),
                               pointer_mean(soft, x, k, turns).numpy(), atol=1e-5)  # fmt: skip


def _neighbour_ahead(k: int, geo: TurnGeometry) -> th.Tensor:
    """One drone flying east at full speed towards a hovering neighbour one collision
    radius ahead of its next step."""
    obs = th.zeros(1, neighbour_block(k) + PER_DRONE * geo.m_drones)
    obs[0, VELOCITY] = 1.0
    b = neighbour_block(k)
    obs[0, b] = 1.0  # present
    obs[0, b + 1] = geo.step + geo.collision  # offset east (offset units)
    obs[0, b + 4] = -1.0  # relative velocity: it hovers
    return obs


def test_turn_features_see_a_neighbour_ahead_and_numpy_agrees() -> None:
    k, turns = 3, POINTER_TURNS_DEG
    geo = TurnGeometry(4, step=0.1, collision=0.05, proximity=0.2)
    obs = _neighbour_ahead(k, geo)
    east = th.tensor([[1.0, 0.0]])
    feats = turn_features(obs, east, k, turns, geo)[0]
    assert feats.shape == (len(turns), 3)
    # straight on ends one collision radius short of it: inside 1.25 radii
    assert float(feats[0, 0]) == pytest.approx(1 - 1 / 1.25, abs=1e-5)
    assert float(feats[0, 1]) > 0.9
    # turning 70 degrees keeps clearest: every feature smaller than straight on's
    assert bool((feats[5] < feats[0]).all()) and bool((feats[6] < feats[0]).all())
    np.testing.assert_allclose(
        turn_features_np(obs.numpy(), east.numpy(), k, turns, geo), feats[None].numpy(), atol=1e-5
    )
    absent = obs.clone()
    absent[0, neighbour_block(k)] = 0.0  # no neighbour: nothing to keep clear of
    assert float(turn_features(absent, east, k, turns, geo).abs().max()) < 1e-6


def test_turn_features_weighted_into_the_turn_scores_in_torch_and_numpy() -> None:
    k, turns = 3, POINTER_TURNS_DEG
    geo = TurnGeometry(4, step=0.1, collision=0.05, proximity=0.2)
    obs = _neighbour_ahead(k, geo).repeat(2, 1)
    obs[:, SELF : SELF + 2] = th.tensor([1.0, 0.0])  # the truck lies east
    obs[:, neighbour_block(k) + 2] = 0.02  # the neighbour a little north: turning right is clearer
    head = th.zeros(2, head_size(k, turns))
    head[:, 1] = 50.0  # fly to the truck
    angles = th.deg2rad(th.tensor(turns))
    head[:, 2 + k : 2 + k + len(turns)] = -10.0 * (1.0 - th.cos(angles))  # small turns first
    weights = th.tensor([0.0, -40.0, 0.0])  # a strong dislike of a collision ahead
    mean, _, scores = pointer_parts(head, obs, k, turns, geo, weights)
    assert scores is not None and int(scores[0].argmax()) != 0  # it turns
    assert float(mean[0, 1]) < -0.2  # turned right, south-east
    np.testing.assert_allclose(
        pointer_mean_np(head.numpy(), obs.numpy(), k, turns, geo, weights.numpy()),
        mean.numpy(),
        atol=1e-5,
    )
    plain = pointer_mean(head, obs, k, turns)  # without the features it keeps straight on
    assert th.allclose(plain[0], th.tensor([1.0, 0.0]), atol=3e-4)
