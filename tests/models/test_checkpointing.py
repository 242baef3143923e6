"""Activation checkpointing over the full batch: the same step as without it, BatchNorm's running
statistics updated once; the memory estimate switches it on only above the budget."""

from __future__ import annotations

import copy

import pytest
import torch
from torch import nn

from mulvprl.memory import GIB, MemoryBudgetError, MemoryEstimate, estimate, plan_checkpointing
from mulvprl.models import DeepExplorerHead, DeepExplorerNet, LSTMTemporal, ResNet8Trunk
from mulvprl.models.checkpointing import Checkpointable
from mulvprl.models.resnet import ResNetEncoder


def saved_count(module: nn.Module, x: torch.Tensor) -> int:
    """Tensors autograd keeps for the backward pass of module(x)."""
    count = 0

    def pack(t: torch.Tensor) -> torch.Tensor:
        nonlocal count
        count += 1
        return t

    with torch.autograd.graph.saved_tensors_hooks(pack, lambda t: t):
        module(x)
    return count


@pytest.mark.parametrize(
    "make", [lambda: ResNetEncoder(18), lambda: ResNet8Trunk()], ids=["resnet18", "resnet8"]
)
def test_checkpointed_step_matches_the_plain_one(make) -> None:
    torch.manual_seed(0)
    plain = make().train()
    checkpointed = copy.deepcopy(plain)
    checkpointed.checkpointing = True
    x = torch.rand(12, 1, 48, 64)
    assert saved_count(checkpointed, x) < saved_count(plain, x) / 4  # it does checkpoint
    plain.load_state_dict(checkpointed.state_dict())  # the counting passes updated statistics

    plain(x).square().mean().backward()
    checkpointed(x).square().mean().backward()

    for (name, p), q in zip(plain.named_parameters(), checkpointed.parameters(), strict=True):
        assert (p.grad - q.grad).norm() <= 1e-5 * p.grad.norm(), name
    for (name, a), b in zip(plain.named_buffers(), checkpointed.buffers(), strict=True):
        assert torch.equal(a, b), name  # running mean/var and num_batches_tracked: updated once


def test_checkpointing_is_off_in_eval_and_without_gradients() -> None:
    trunk = ResNet8Trunk().train()
    trunk.checkpointing = True
    x = torch.rand(2, 1, 48, 64)
    with torch.no_grad():
        reference = trunk.eval()(x)
    assert torch.equal(trunk(x), reference)


def tiny_imitation_stage() -> nn.Module:
    from mulvprl.lightning_modules import ImitationStage

    network = DeepExplorerNet(
        ResNetEncoder(18),
        LSTMTemporal(512, 32, 1),
        nn.Linear(32, 512),
        DeepExplorerHead(512, 16),
    )
    return ImitationStage(network, optimizer=torch.optim.Adam)


def test_estimate_leaves_the_stage_and_random_stream_alone() -> None:
    stage = tiny_imitation_stage()
    state = {k: v.clone() for k, v in stage.state_dict().items()}
    rng = torch.get_rng_state()
    estimated = estimate(stage, batch_size=8, frames=3, image_size=(48, 64), future=True)
    assert torch.equal(torch.get_rng_state(), rng)
    for key, value in stage.state_dict().items():
        assert torch.equal(value, state[key]), key
    assert estimated.checkpointed is not None
    assert 0 < estimated.checkpointed < estimated.activations
    bigger = estimate(stage, batch_size=16, frames=3, image_size=(48, 64), future=True)
    assert bigger.activations == pytest.approx(2 * estimated.activations, rel=0.01)


def fixed_estimate(activations_gb: float, checkpointed_gb: float | None) -> MemoryEstimate:
    ckpt = None if checkpointed_gb is None else int(checkpointed_gb * GIB)
    return MemoryEstimate(0, 0, 0, 0, 0, int(activations_gb * GIB), ckpt)


def encoders(stage: nn.Module) -> list[bool]:
    return [m.checkpointing for m in stage.modules() if isinstance(m, Checkpointable)]


def test_budget_switches_checkpointing_on_only_when_the_plain_step_exceeds_it() -> None:
    stage = tiny_imitation_stage()
    assert not plan_checkpointing(stage, fixed_estimate(1, 0.5), 2, "auto", "x")
    assert encoders(stage) == [False]
    assert plan_checkpointing(stage, fixed_estimate(3, 0.5), 2, "auto", "x")
    assert encoders(stage) == [True]
    assert not plan_checkpointing(stage, fixed_estimate(3, 0.5), 4, "auto", "x")
    assert encoders(stage) == [False]
    assert plan_checkpointing(stage, fixed_estimate(1, 0.5), 2, "always", "x")


def test_a_step_that_cannot_fit_says_so_in_one_line() -> None:
    stage = tiny_imitation_stage()
    what = "experiment=deepexplorer_sil data=hdin stage train"
    with pytest.raises(MemoryBudgetError) as info:
        plan_checkpointing(stage, fixed_estimate(30, 20), 16, "auto", what)
    message = str(info.value)
    assert "\n" not in message
    assert what in message and "20.0 GiB with activation checkpointing" in message
    for advice in ("data.batch_size", "data.width", "memory.budget_gb=16"):
        assert advice in message
    with pytest.raises(MemoryBudgetError, match=r"or memory\.checkpointing=auto"):
        plan_checkpointing(stage, fixed_estimate(30, 10), 16, "never", what)
    with pytest.raises(MemoryBudgetError, match=r"memory\.checkpointing='sometimes'"):
        plan_checkpointing(stage, fixed_estimate(1, 1), 16, "sometimes", what)
