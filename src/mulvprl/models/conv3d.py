"""3D convolutions over the frame sequence, the front of the 3D LSTM baseline (Du et al. 2019)."""

from __future__ import annotations

import torch
from torch import nn


class Conv3DStack(nn.Module):
    """3×3×3 conv → BN → ReLU layers, spatial stride 2, time kept: (B, T, C, H, W) → (B, T, D).

    Each layer mixes neighbouring frames; space is then average-pooled so an LSTM
    (`LSTMTemporal`) can read the per-time-step features. `out_dim` = the last width.
    """

    def __init__(self, in_channels: int = 1, channels: tuple[int, ...] = (16, 32, 64)) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        for width in channels:
            layers += [
                nn.Conv3d(in_channels, width, 3, stride=(1, 2, 2), padding=1, bias=False),
                nn.BatchNorm3d(width),
                nn.ReLU(inplace=True),
            ]
            in_channels = width
        self.layers = nn.Sequential(*layers)
        self.out_dim = channels[-1]

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        x = self.layers(frames.transpose(1, 2))  # (B, C, T, H, W)
        return x.mean(dim=(-2, -1)).transpose(1, 2)

    def stream_parts(self) -> None:
        """None: every layer mixes neighbouring frames, so no frame has an embedding of its own."""
        return None
