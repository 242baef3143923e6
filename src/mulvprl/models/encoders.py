"""Frame encoders built on the ResNet8 trunk: (N, C, H, W) float → (N, D)."""

from __future__ import annotations

import math

import torch
from torch import nn

from mulvprl.models.layers import KerasLinear, keras_batchnorm1d
from mulvprl.models.resnet8 import ResNet8Trunk
from mulvprl.precision import at_least_float32


class DroNetEncoder(nn.Module):
    """DroNet's encoder: ResNet8 trunk → Flatten → ReLU → Dropout; `out_dim` = flattened size.

    DroNet puts its two Dense(·, 1) heads straight on this vector (6272-d at 200×200).
    """

    def __init__(
        self, input_size: tuple[int, int] = (200, 200), dropout: float = 0.5, in_channels: int = 1
    ) -> None:
        super().__init__()
        self.trunk = ResNet8Trunk(in_channels)
        self.out_dim = math.prod(self.trunk.output_shape(input_size))
        self.tail = nn.Sequential(nn.Flatten(), nn.ReLU(), nn.Dropout(dropout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.tail(self.trunk(x))

    def l2_kernels(self) -> list[nn.Parameter]:
        """Kernels that carry the Keras L2 regulariser."""
        return self.trunk.l2_kernels()


class MulVPRLEncoder(nn.Module):
    """MulVPRL's `Enc`: ResNet8 trunk → Flatten → ReLU → Dropout → Linear(·, D) → BatchNorm1d(D).

    `input_size` is (H, W); it fixes the flattened size (10240 at 244×324, 6272 at 200×200).
    """

    def __init__(
        self,
        input_size: tuple[int, int],
        embed_dim: int = 128,
        dropout: float = 0.5,
        in_channels: int = 1,
    ) -> None:
        super().__init__()
        self.trunk = ResNet8Trunk(in_channels)
        flat = math.prod(self.trunk.output_shape(input_size))
        self.tail = nn.Sequential(
            nn.Flatten(),
            nn.ReLU(),
            nn.Dropout(dropout),
            KerasLinear(flat, embed_dim),
            keras_batchnorm1d(embed_dim),
        )
        self.out_dim = embed_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        features = self.trunk(x)
        # Under autocast only the trunk (nearly all the FLOPs) runs in bfloat16: the embedding,
        # which stage I contrasts at temperature τ, is computed in float32.
        with torch.autocast(x.device.type, enabled=False):
            return self.tail(at_least_float32(features))

    def l2_kernels(self) -> list[nn.Parameter]:
        """Kernels that carry the Keras L2 regulariser."""
        return self.trunk.l2_kernels()
