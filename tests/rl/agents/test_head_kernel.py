"""The compiled pointer head gives the torch head's means and autograd's gradients."""

from __future__ import annotations

import pytest
import torch as th
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

from rl.agents.head_kernel import compiled_head_applies, pointer_mean_compiled
from rl.agents.heads import head_size, pointer_mean
from rl.agents.numpy_actor import POINTER_TURNS_DEG
from rl.agents.policy import MappoPolicy
from rl.agents.turns import TurnGeometry, neighbour_block
from rl.sim.observations import CARRYING, PER_CUSTOMER, PER_DRONE, SELF, TRUCK

K = 4
GEO = TurnGeometry(3, step=0.2, collision=0.08, proximity=0.3)
#: (turns, geometry): the pointer-turn head, its turns without closeness, the plain pointer.
HEADS = {
    "pointer-turn": (POINTER_TURNS_DEG, GEO),
    "turns-only": (POINTER_TURNS_DEG, None),
    "pointer": ((), None),
}


def _batch(seed: int, rows: int, dtype: th.dtype) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """Observations with 0/1 flags (customers present, carrying, neighbours present) and
    neighbours within a few steps, so that every closeness feature is live somewhere; head
    outputs and gap weights of either sign."""
    gen = th.Generator().manual_seed(seed)
    width = neighbour_block(K) + PER_DRONE * GEO.m_drones
    obs = th.rand(rows, width, generator=gen, dtype=dtype) * 0.8 - 0.4
    flags = [CARRYING] + [SELF + TRUCK + PER_CUSTOMER * i for i in range(K)]
    flags += [neighbour_block(K) + PER_DRONE * n for n in range(GEO.m_drones)]
    obs[:, flags] = (th.rand(rows, len(flags), generator=gen, dtype=dtype) > 0.4).to(dtype)
    head = th.randn(rows, head_size(K, POINTER_TURNS_DEG), generator=gen, dtype=dtype) * 2
    gap_w = th.randn(3, generator=gen, dtype=dtype) * 3
    return obs, head, gap_w


def _outputs(name: str, head: th.Tensor) -> th.Tensor:
    """The head outputs a head of kind ``name`` has (no turn scores for the plain pointer)."""
    turns = HEADS[name][0]
    return head if turns else th.cat([head[:, : 2 + K], head[:, -2:]], dim=1)


@pytest.mark.parametrize("name", HEADS)
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_kernel_gives_the_torch_heads_mean_and_gradients(name: str, seed: int) -> None:
    turns, geo = HEADS[name]
    obs, head, gap_w = _batch(seed, 64, th.float64)
    out = _outputs(name, head).requires_grad_()
    weights = gap_w.clone().requires_grad_() if geo is not None else None
    want = pointer_mean(out, obs, K, turns, geo, weights)
    got = pointer_mean_compiled(out, obs, K, turns, geo, weights)
    assert th.allclose(got, want, rtol=0.0, atol=1e-12)
    grad = th.randn(want.shape, generator=th.Generator().manual_seed(seed), dtype=th.float64)
    inputs = (out,) if weights is None else (out, weights)
    for g_want, g_got in zip(th.autograd.grad(want, inputs, grad),
                             th.autograd.grad(got, inputs, grad), strict=True):  # fmt: skip
        assert th.allclose(g_got, g_want, rtol=1e-9, atol=1e-10)


def test_the_kernels_backward_pass_is_the_derivative_of_its_forward_pass() -> None:
    obs, head, gap_w = _batch(3, 12, th.float64)
    turns, geo = HEADS["pointer-turn"]

    def mean(h: th.Tensor, w: th.Tensor) -> th.Tensor:
        return pointer_mean_compiled(h, obs, K, turns, geo, w)

    assert th.autograd.gradcheck(mean, (head.requires_grad_(), gap_w.requires_grad_()))


def test_float32_means_agree_and_come_back_in_float32() -> None:
    obs, head, gap_w = _batch(7, 256, th.float32)
    turns, geo = HEADS["pointer-turn"]
    got = pointer_mean_compiled(head, obs, K, turns, geo, gap_w)
    assert got.dtype == th.float32
    assert th.allclose(got, pointer_mean(head, obs, K, turns, geo, gap_w), atol=1e-6)


def test_other_devices_and_dtypes_use_the_torch_head() -> None:
    assert compiled_head_applies(th.zeros(1, 2))
    assert not compiled_head_applies(th.zeros(1, 2, dtype=th.bfloat16))
    assert not compiled_head_applies(th.zeros(1, 2, device="meta"))
    obs, head, _ = _batch(1, 8, th.float32)
    half = head.to(th.bfloat16)
    got = pointer_mean_compiled(half, obs.to(th.bfloat16), K, POINTER_TURNS_DEG)
    assert th.equal(got, pointer_mean(half, obs.to(th.bfloat16), K, POINTER_TURNS_DEG))


def test_observations_without_the_neighbour_slots_are_refused() -> None:
    obs, head, gap_w = _batch(1, 4, th.float32)
    with pytest.raises(ValueError, match="entries"):
        pointer_mean_compiled(head, obs[:, :-1], K, POINTER_TURNS_DEG, GEO, gap_w)


def test_the_policy_flies_its_head_through_the_kernel_and_trains_after_a_rollout() -> None:
    """A rollout pass (no_grad, which the policy runs in inference mode) and then an
    update pass: the means are the torch head's, and the update's gradients reach the head."""
    obs, _, _ = _batch(5, 32, th.float32)
    box = spaces.Box(-10.0, 10.0, (obs.shape[1],))
    policy = MappoPolicy(box, spaces.Box(-1.0, 1.0, (2,)), lambda _: 1e-3,
                         local_dim=obs.shape[1], n_actions=0, actor_head="pointer-turn",
                         k_customers=K, turn_geometry=GEO.as_tuple())  # fmt: skip
    assert policy.gap_weights is not None
    with th.no_grad():
        actions, _, _ = policy(obs)
    assert actions.shape == (32, 2)
    values, log_prob, _ = policy.evaluate_actions(obs, actions.clone())
    (values.sum() + log_prob.sum()).backward()  # type: ignore[no-untyped-call]
    assert policy.action_net.weight.grad is not None
    assert float(policy.action_net.weight.grad.abs().sum()) > 0.0
    latent = policy.mlp_extractor.forward_actor(obs)
    head = policy.action_net(latent)
    want = pointer_mean(head, obs, K, policy.turns_deg, policy.turn_geometry, policy.gap_weights)
    assert th.allclose(policy.actor_logits(obs), want, atol=1e-6)
