"""Tiny instances of every wiring the streaming policy must fly (random weights, 24×32 frames)."""

from __future__ import annotations

from functools import partial

import torch
from torch import nn

from mulvprl.lightning_modules import SupervisedStage
from mulvprl.losses import BetaSchedule, MulSLLoss
from mulvprl.models import (
    Conv3DStack,
    DeepExplorerHead,
    DeepExplorerNet,
    DroNetEncoder,
    FrameSequenceEncoder,
    GRUTemporal,
    KerasLinear,
    LastFrame,
    LSTMTemporal,
    MulVPRLEncoder,
    ProspectiveBackbone,
    StreamParts,
    TaskHeads,
    stream_parts_of,
)

SIZE = (24, 32)  # H, W


class SupervisedNet(nn.Module):
    """A sequence encoder (B, T, C, H, W) → (B, D) with task heads, {task: (B,)}: a plain
    network (no stage around it) for the wirings the streaming policy and export must handle."""

    def __init__(self, sequence_encoder: nn.Module, heads: TaskHeads) -> None:
        super().__init__()
        self.sequence_encoder = sequence_encoder
        self.heads = heads

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        return self.heads(self.sequence_encoder(frames))

    def stream_parts(self) -> StreamParts | None:
        """The sequence encoder's parts, then the heads (None if it cannot stream)."""
        parts = stream_parts_of(self.sequence_encoder)
        return None if parts is None else parts.then(self.heads)


def mulvprl_stage(tasks: tuple[str, ...] = ("steer", "coll")) -> SupervisedStage:
    torch.manual_seed(0)
    backbone = ProspectiveBackbone(
        MulVPRLEncoder(SIZE, embed_dim=16),
        GRUTemporal(16, 24),
        {task: KerasLinear(24, 16) for task in tasks},
    )
    stage = SupervisedStage(
        backbone,
        TaskHeads(16, tasks),
        optimizer=partial(torch.optim.Adam, lr=1e-3),
        loss=MulSLLoss(beta=BetaSchedule(decay=1.0, epoch0=0)),
    )
    # non-trivial BN statistics, so that eval mode matters
    for m in stage.modules():
        if isinstance(m, nn.BatchNorm1d | nn.BatchNorm2d):
            m.running_mean.uniform_(-0.1, 0.1)
            m.running_var.uniform_(0.5, 1.5)
    return stage.eval()


def dronet_net() -> SupervisedNet:
    torch.manual_seed(1)
    encoder = DroNetEncoder(SIZE)
    return SupervisedNet(
        FrameSequenceEncoder(encoder, LastFrame(encoder.out_dim)), TaskHeads(encoder.out_dim)
    ).eval()


def dronet_stage() -> SupervisedStage:
    """A one-stage system: heads on a FrameSequenceEncoder trained end to end."""
    net = dronet_net()
    return SupervisedStage(
        net.sequence_encoder,
        net.heads,
        optimizer=partial(torch.optim.Adam, lr=1e-3),
        loss=MulSLLoss(beta=BetaSchedule(decay=1.0, epoch0=0)),
        freeze_backbone=False,
    ).eval()


def deepexplorer_net() -> DeepExplorerNet:
    torch.manual_seed(2)
    return DeepExplorerNet(
        MulVPRLEncoder(SIZE, embed_dim=16),
        GRUTemporal(16, 24),
        nn.Linear(24, 16),
        DeepExplorerHead(16, 8),
    ).eval()


class Doubled(nn.Module):
    """Exposes MulVPRL's parts but post-processes them: the split must not be trusted."""

    def __init__(self) -> None:
        super().__init__()
        inner = mulvprl_stage()
        self.backbone, self.heads = inner.backbone, inner.heads

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        return {k: 2 * v for k, v in self.heads(self.backbone(frames)).items()}


def sequential_net() -> SupervisedNet:
    """A sequence encoder inside an nn.Sequential: streams through its first module."""
    torch.manual_seed(4)
    encoder = DroNetEncoder(SIZE)
    inner = FrameSequenceEncoder(encoder, LastFrame(encoder.out_dim))
    return SupervisedNet(nn.Sequential(inner, nn.Tanh()), TaskHeads(encoder.out_dim)).eval()


class Opaque(nn.Module):
    """A module that does not say how it streams: mean brightness of the window's frames."""

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        return {"steer": frames.mean(dim=(2, 3, 4)) @ torch.linspace(-1, 1, frames.shape[1])}


def conv3d_lstm_net() -> SupervisedNet:
    """The 3D LSTM wiring: no per-frame encoder, so the window is re-encoded every frame."""
    torch.manual_seed(3)
    return SupervisedNet(
        nn.Sequential(Conv3DStack(channels=(4, 8)), LSTMTemporal(8, 8, num_layers=1)),
        TaskHeads(8),
    ).eval()
