"""Activation checkpointing over the full batch, with BatchNorm's running statistics updated once.

Splitting a batch into micro-batches would change what train-mode BatchNorm normalises by, so the
encoders keep the whole batch and instead drop the activations inside each segment (a ResNet
block, a stem), recomputing them in the backward pass. `torch.utils.checkpoint` alone would let
the recomputation update the running statistics (and `num_batches_tracked`) a second time; here
they are put back after it, so checkpointing changes nothing but the memory.

A ResNet18/34 stem (conv 7×7/64 → BN → ReLU → max-pool) at full resolution is the largest
activation of all (64 channels at half the input size, per frame); recomputing it whole would
need several of those tensors at once, so `conv_bn_relu_pool` recomputes it in chunks of frames,
with BatchNorm's backward pass written out over the whole batch's statistics.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

import torch
import torch.nn.functional as F
from torch import nn
from torch.nn.modules.batchnorm import _BatchNorm
from torch.utils.checkpoint import checkpoint

# Frames per chunk of `conv_bn_relu_pool`'s recomputation.
STEM_CHUNK = 16


class Checkpointable:
    """Mixin of the modules that can checkpoint their segments; `mulvprl.memory` switches
    `checkpointing` on when a batch's activations would not fit the memory budget."""

    checkpointing: bool = False

    def run_segment(
        self,
        function: Callable[..., torch.Tensor],
        *inputs: torch.Tensor,
        checkpointed: Callable[..., torch.Tensor] | None = None,
    ) -> torch.Tensor:
        """`function(*inputs)`; when `checkpointing` is on and gradients are taken, the same
        through `checkpoint_once`, or through `checkpointed(*inputs)` where the segment has
        its own memory-saving version."""
        assert isinstance(self, nn.Module)
        if _segment_observer is not None:
            return _segment_observer(function, inputs, checkpointed is not None)
        if not (self.checkpointing and self.training and torch.is_grad_enabled()):
            return function(*inputs)
        if checkpointed is not None:
            return checkpointed(*inputs)
        return checkpoint_once(self, function, *inputs)


@contextmanager
def running_stats_frozen(module: nn.Module) -> Iterator[None]:
    """BatchNorm layers in `module` run as they are, then get their running statistics and
    `num_batches_tracked` back. (Switching `track_running_stats` off instead would change which
    tensors BatchNorm saves, and the recomputation must save the same ones.)"""
    norms = [m for m in module.modules() if isinstance(m, _BatchNorm) and m.track_running_stats]
    saved = [
        [b.clone() for b in (m.running_mean, m.running_var, m.num_batches_tracked)] for m in norms
    ]
    try:
        yield
    finally:
        with torch.no_grad():
            for m, (mean, var, count) in zip(norms, saved, strict=True):
                m.running_mean.copy_(mean)
                m.running_var.copy_(var)
                m.num_batches_tracked.copy_(count)


def checkpoint_once(
    owner: nn.Module, function: Callable[..., torch.Tensor], *inputs: torch.Tensor
) -> torch.Tensor:
    """`torch.utils.checkpoint` of `function(*inputs)`; the backward pass's recomputation leaves
    the running statistics of `owner`'s BatchNorm layers alone."""
    calls = 0

    def run(*args: torch.Tensor) -> torch.Tensor:
        nonlocal calls
        calls += 1
        if calls == 1:
            return function(*args)
        with running_stats_frozen(owner):
            return function(*args)

    return checkpoint(run, *inputs, use_reentrant=False)


def conv_bn_relu_pool(
    conv: nn.Conv2d, bn: nn.BatchNorm2d, pool: nn.MaxPool2d, x: torch.Tensor
) -> torch.Tensor:
    """pool(relu(bn(conv(x)))) in train mode, keeping only `x` for the backward pass.

    The forward pass runs the modules themselves over the whole batch (so the output and the
    running statistics are exactly the plain ones); the backward pass recomputes chunk by chunk.
    """
    return _ConvBNReLUPool.apply(x, conv.weight, bn.weight, bn.bias, conv, bn, pool)


class _ConvBNReLUPool(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, conv_weight, bn_weight, bn_bias, conv, bn, pool):
        y = conv(x)
        var, mean = torch.var_mean(y, dim=(0, 2, 3), correction=0)
        out = pool(F.relu(bn(y), inplace=True))
        ctx.save_for_backward(x, conv_weight, bn_weight, bn_bias, mean, torch.rsqrt(var + bn.eps))
        ctx.conv, ctx.pool = conv, pool
        return out

    @staticmethod
    def backward(ctx, grad_out):
        x, conv_weight, gamma, beta, mean, invstd = ctx.saved_tensors
        chunks = list(zip(x.split(STEM_CHUNK), grad_out.split(STEM_CHUNK), strict=True))
        shape = (1, -1, 1, 1)

        def grad_pre_relu(xc: torch.Tensor, gc: torch.Tensor) -> tuple[torch.Tensor, ...]:
            """(dL/d bn-output, normalised conv output) of one chunk, recomputed."""
            with torch.no_grad():
                xhat = (
                    F.conv2d(xc, conv_weight, None, ctx.conv.stride, ctx.conv.padding)
                    - mean.view(shape)
                ) * invstd.view(shape)
                a = (xhat * gamma.view(shape) + beta.view(shape)).relu_()
            with torch.enable_grad():
                a.requires_grad_()
                (grad,) = torch.autograd.grad(ctx.pool(a), a, gc)
            return grad.mul_(a > 0), xhat

        sum_g = torch.zeros_like(mean, dtype=torch.float64)
        sum_gx = torch.zeros_like(mean, dtype=torch.float64)
        for xc, gc in chunks:
            g, xhat = grad_pre_relu(xc, gc)
            sum_g += g.sum(dim=(0, 2, 3), dtype=torch.float64)
            sum_gx += (g * xhat).sum(dim=(0, 2, 3), dtype=torch.float64)
        count = x.shape[0] * xhat.shape[2] * xhat.shape[3]
        mean_g, mean_gx = (sum_g / count).to(mean.dtype), (sum_gx / count).to(mean.dtype)
        grad_w = torch.zeros_like(conv_weight)
        grad_x = []
        for xc, gc in chunks:
            g, xhat = grad_pre_relu(xc, gc)
            gy = (g - mean_g.view(shape) - xhat * mean_gx.view(shape)) * (gamma * invstd).view(
                shape
            )
            with torch.enable_grad():
                w = conv_weight.detach().requires_grad_()
                xin = xc.detach().requires_grad_(ctx.needs_input_grad[0])
                y = F.conv2d(xin, w, None, ctx.conv.stride, ctx.conv.padding)
                grads = torch.autograd.grad(y, [w, xin] if xin.requires_grad else [w], gy)
            grad_w += grads[0]
            if xin.requires_grad:
                grad_x.append(grads[1])
        return (
            torch.cat(grad_x) if grad_x else None,
            grad_w,
            sum_gx.to(gamma.dtype),
            sum_g.to(beta.dtype),
            None,
            None,
            None,
        )


# Set by `mulvprl.memory` while it measures a model: runs every segment plainly, noting which
# activations it saves (and whether it has its own checkpointed version).
_segment_observer: Callable[[Callable, tuple[torch.Tensor, ...], bool], torch.Tensor] | None = None
