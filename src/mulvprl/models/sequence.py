"""Sequence encoders: (B, T, C, H, W) frames → (B, D), from a frame encoder and a temporal model."""

from __future__ import annotations

import torch
from torch import nn

from mulvprl.models.streaming import StreamParts


def encode_frames(encoder: nn.Module, frames: torch.Tensor) -> torch.Tensor:
    """Run a frame encoder over all B·T frames in one pass: (B, T, C, H, W) → (B, T, D)."""
    b, t = frames.shape[:2]
    return encoder(frames.flatten(0, 1)).unflatten(0, (b, t))


class FrameSequenceEncoder(nn.Module):
    """Per-frame encoder followed by a temporal model (DroNet, PilotNet, MulVPRL_Enc, ...)."""

    def __init__(self, encoder: nn.Module, temporal: nn.Module) -> None:
        super().__init__()
        self.encoder = encoder
        self.temporal = temporal
        self.out_dim: int = temporal.out_dim if temporal.out_dim is not None else encoder.out_dim

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        return self.temporal(encode_frames(self.encoder, frames))

    def stream_parts(self) -> StreamParts:
        """The encoder per frame, the temporal model on the window."""
        return StreamParts(self.encoder, self.temporal)

    def l2_kernels(self) -> list[nn.Parameter]:
        """The encoder's Keras-L2 kernels, if it has any."""
        return self.encoder.l2_kernels() if hasattr(self.encoder, "l2_kernels") else []
