"""DroNet's ResNet8 trunk (Loquercio et al. 2018), the shared frame encoder of MulVPRL."""

from __future__ import annotations

from itertools import pairwise

import torch
from torch import nn

from mulvprl.errors import MulvprlError
from mulvprl.models.checkpointing import Checkpointable
from mulvprl.models.layers import SameConv2d, keras_batchnorm2d


class ResidualBlock(nn.Module):
    """BN→ReLU→conv3×3/2→BN→ReLU→conv3×3/1, plus a 1×1/2 conv shortcut of the block input."""

    def __init__(self, in_channels: int, out_channels: int) -> None:
        super().__init__()
        self.bn1 = keras_batchnorm2d(in_channels)
        self.conv1 = SameConv2d(in_channels, out_channels, 3, stride=2, he_normal=True)
        self.bn2 = keras_batchnorm2d(out_channels)
        self.conv2 = SameConv2d(out_channels, out_channels, 3, stride=1, he_normal=True)
        self.shortcut = SameConv2d(in_channels, out_channels, 1, stride=2)
        self.relu = nn.ReLU()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.conv1(self.relu(self.bn1(x)))
        y = self.conv2(self.relu(self.bn2(y)))
        return y + self.shortcut(x)


class ResNet8Trunk(Checkpointable, nn.Module):
    """Convolutional part of ResNet8: (N, C, H, W) → (N, 128, H', W'), see `output_shape`.

    Layer for layer as DroNet's Keras `resnet8`: conv 5×5/32 stride 2 'same', max-pool 3×3
    stride 2 'valid', residual blocks of 32, 64 and 128 channels. 324×244 (W×H) gives
    (128, 8, 10); 200×200 gives (128, 7, 7).
    """

    channels: tuple[int, int, int] = (32, 64, 128)

    def __init__(self, in_channels: int = 1) -> None:
        super().__init__()
        self.stem = SameConv2d(in_channels, 32, 5, stride=2)
        self.pool = nn.MaxPool2d(3, stride=2)
        widths = (32, *self.channels)
        self.blocks = nn.Sequential(*(ResidualBlock(a, b) for a, b in pairwise(widths)))
        self.out_channels = self.channels[-1]
        # Channels-last kernels and activations run the convolutions and the max-pool about 2×
        # faster on CPU (oneDNN) and suit tensor cores; flattening still reads (C, H, W) order.
        self.to(memory_format=torch.channels_last)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.run_segment(self.stem_and_pool, x.contiguous(memory_format=torch.channels_last))
        for block in self.blocks:
            x = self.run_segment(block, x)
        return x

    def stem_and_pool(self, x: torch.Tensor) -> torch.Tensor:
        return self.pool(self.stem(x))

    def output_shape(self, input_size: tuple[int, int]) -> tuple[int, int, int]:
        """(C, H, W) of the output for an (H, W) input, without running the network."""
        h, w = input_size
        h, w = -(-h // 2), -(-w // 2)  # stem, 'same' stride 2: ceil
        if h < 3 or w < 3:
            raise MulvprlError(f"input_size {input_size}: ResNet8 needs at least 5×5 pixels")
        h, w = (h - 3) // 2 + 1, (w - 3) // 2 + 1  # 'valid' max-pool
        for _ in self.blocks:
            h, w = -(-h // 2), -(-w // 2)
        return self.out_channels, h, w

    def l2_kernels(self) -> list[nn.Parameter]:
        """The six 3×3 kernels that carry DroNet's Keras L2 regulariser (1e-4)."""
        return [p for block in self.blocks for p in (block.conv1.weight, block.conv2.weight)]
