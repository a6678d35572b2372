"""norm_linear: LayerNorm + Linear with the weight's gradient on a helper thread gives
autograd's values to the bit."""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import pytest
import torch as th
from hypothesis import given, settings
from hypothesis import strategies as st
from torch import nn
from torch.nn import functional as F

from rl.agents.norm_linear import norm_linear


@pytest.fixture(scope="module")
def helper() -> Iterator[ThreadPoolExecutor]:
    with ThreadPoolExecutor(1, initializer=th.set_num_threads, initargs=(1,)) as pool:
        yield pool


def _layers(n_in: int, n_out: int, seed: int) -> tuple[nn.LayerNorm, nn.Linear]:
    th.manual_seed(seed)
    norm, linear = nn.LayerNorm(n_in), nn.Linear(n_in, n_out)
    with th.no_grad():  # away from the initial 1 / 0, so that their gradients matter
        norm.weight.uniform_(0.5, 1.5)
        norm.bias.uniform_(-0.2, 0.2)
    return norm, linear


def _grads(*modules: nn.Module) -> list[th.Tensor | None]:
    return [None if p.grad is None else p.grad.clone() for m in modules for p in m.parameters()]


@settings(max_examples=25, deadline=None)
@given(rows=st.integers(1, 300), n_in=st.integers(2, 120), n_out=st.integers(1, 70),
       sliced=st.booleans(), seed=st.integers(0, 10_000))  # fmt: skip
def test_forward_and_gradients_are_autograds_bits(
    helper: ThreadPoolExecutor, rows: int, n_in: int, n_out: int, sliced: bool, seed: int
) -> None:
    norm, linear = _layers(n_in, n_out, seed)
    full = th.randn(rows, n_in + 3) * 2
    x = full[:, :n_in] if sliced else full[:, :n_in].contiguous()  # the local critic slices
    g = th.randn(rows, n_out)
    theirs = F.linear(F.layer_norm(x, (n_in,), norm.weight, norm.bias, norm.eps),
                      linear.weight, linear.bias)  # fmt: skip
    theirs.backward(g)
    their_grads = _grads(norm, linear)
    for p in (*norm.parameters(), *linear.parameters()):
        p.grad = None
    ours = norm_linear(x, norm, linear, helper)
    assert ours.grad_fn is not None and "NormLinear" in type(ours.grad_fn).__name__
    ours.backward(g)
    assert th.equal(ours, theirs)
    for a, b in zip(_grads(norm, linear), their_grads, strict=True):
        assert a is not None and b is not None and th.equal(a, b)


def test_a_frozen_weight_gets_no_gradient(helper: ThreadPoolExecutor) -> None:
    norm, linear = _layers(8, 4, 0)
    linear.weight.requires_grad_(False)
    norm_linear(th.randn(5, 8), norm, linear, helper).sum().backward()
    assert linear.weight.grad is None
    assert linear.bias.grad is not None and norm.weight.grad is not None


def test_plain_autograd_without_helper_gradients_or_for_an_input_with_gradient(
    helper: ThreadPoolExecutor,
) -> None:
    """No helper, no gradients (the rollouts), or an input that wants its gradient: the
    plain operations."""
    norm, linear = _layers(8, 4, 1)
    x = th.randn(5, 8)
    assert "NormLinear" not in type(norm_linear(x, norm, linear, None).grad_fn).__name__
    with th.no_grad():
        assert norm_linear(x, norm, linear, helper).grad_fn is None
    wants = x.clone().requires_grad_(True)
    norm_linear(wants, norm, linear, helper).sum().backward()
    assert wants.grad is not None and wants.grad.abs().sum() > 0
