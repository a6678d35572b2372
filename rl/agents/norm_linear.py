"""A LayerNorm followed by a Linear layer, whose backward pass runs on two threads.

The central critic's first layer (LayerNorm, then 396 -> 128 on paper-s) is the largest
piece of PPO's update: its backward pass is two products of the same size, the weight's
gradient ``g^T y`` and the normalised input's ``g W``, each as long as the forward product.
They do not depend on each other. :func:`norm_linear` computes the weight's on a helper
thread while the calling thread computes the other and the LayerNorm's gradient.

The forward pass and each gradient are the very operations autograd runs for
``F.linear(F.layer_norm(x, ...), weight, bias)`` (``aten::native_layer_norm``, ``addmm``,
its two ``mm`` with the same operand layouts, ``sum_to_size`` for the bias,
``native_layer_norm_backward``), so the values are the same to the bit
(``tests/rl/agents/test_norm_linear.py``). The input gets no gradient (the critic's input
is the observation).
"""

from __future__ import annotations

from concurrent.futures import Executor
from typing import Any

import torch as th
from torch.nn import functional as F


class _NormLinear(th.autograd.Function):
    """``F.linear(F.layer_norm(x), weight, bias)`` with the two-thread backward pass."""

    @staticmethod
    def forward(  # type: ignore[override]
        ctx: Any, x: th.Tensor, norm_weight: th.Tensor, norm_bias: th.Tensor, eps: float,
        weight: th.Tensor, bias: th.Tensor, helper: Executor,
    ) -> th.Tensor:  # fmt: skip
        shape = (x.shape[-1],)
        y, mean, rstd = th.native_layer_norm(x, shape, norm_weight, norm_bias, eps)
        ctx.save_for_backward(x, y, mean, rstd, norm_weight, norm_bias, weight)
        ctx.helper, ctx.bias_shape = helper, bias.shape
        return F.linear(y, weight, bias)

    @staticmethod
    def backward(  # type: ignore[override]
        ctx: Any, grad: th.Tensor
    ) -> tuple[th.Tensor | None, ...]:
        x, y, mean, rstd, norm_weight, norm_bias, weight = ctx.saved_tensors
        need = ctx.needs_input_grad
        weight_grad = ctx.helper.submit(grad.t().mm, y) if need[4] else None
        norm_grads: tuple[th.Tensor | None, th.Tensor | None] = (None, None)
        if need[1] or need[2]:
            grad_y = grad.mm(weight)
            _, gw, gb = th.ops.aten.native_layer_norm_backward(
                grad_y, x, [x.shape[-1]], mean, rstd, norm_weight, norm_bias,
                [False, bool(need[1]), bool(need[2])],
            )  # fmt: skip
            norm_grads = (gw, gb)
        bias_grad = grad.sum_to_size(ctx.bias_shape) if need[5] else None
        w_grad = weight_grad.result() if weight_grad is not None else None
        return None, *norm_grads, None, w_grad, bias_grad, None


def norm_linear(
    x: th.Tensor, norm: th.nn.LayerNorm, linear: th.nn.Linear, helper: Executor | None
) -> th.Tensor:
    """``linear(norm(x))``; with a ``helper`` executor (one thread, one torch thread) and
    gradients on, the weight's gradient is computed on it (see the module docstring)."""
    if helper is None or not th.is_grad_enabled() or x.requires_grad:
        y = F.layer_norm(x, norm.normalized_shape, norm.weight, norm.bias, norm.eps)
        return F.linear(y, linear.weight, linear.bias)
    out: th.Tensor = _NormLinear.apply(x, norm.weight, norm.bias, norm.eps, linear.weight,
                                       linear.bias, helper)  # fmt: skip
    return out
