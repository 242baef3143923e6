"""ResNet18/34 frame encoders (He et al. 2016), written here because torchvision is unavailable.

Used by ACO+CL (ResNet34) and DeepExplorer (ResNet18). Parameter names follow torchvision, so a
torchvision ImageNet state dict saved to a local file loads; nothing is downloaded.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import torch
from torch import nn

from mulvprl.errors import CheckpointError, MulvprlError
from mulvprl.models.checkpointing import Checkpointable, conv_bn_relu_pool

_LAYERS = {18: (2, 2, 2, 2), 34: (3, 4, 6, 3)}


class BasicBlock(nn.Module):
    """Two 3×3 convs with BN, identity shortcut (1×1 conv + BN when the shape changes)."""

    def __init__(self, in_channels: int, out_channels: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, out_channels, 3, stride, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(out_channels)
        self.conv2 = nn.Conv2d(out_channels, out_channels, 3, 1, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(out_channels)
        self.relu = nn.ReLU(inplace=True)
        self.downsample = None
        if stride != 1 or in_channels != out_channels:
            self.downsample = nn.Sequential(
                nn.Conv2d(in_channels, out_channels, 1, stride, bias=False),
                nn.BatchNorm2d(out_channels),
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        y = self.relu(self.bn1(self.conv1(x)))
        return self.relu(self.bn2(self.conv2(y)) + identity)


class ResNetEncoder(Checkpointable, nn.Module):
    """ResNet trunk with global average pooling: (N, C, H, W) → (N, 512), any input size.

    Random initialisation (torchvision's scheme) unless `weights_path` names a local state dict;
    that file must match exactly, except that a classifier (`fc.*`) is ignored and an RGB first
    convolution is summed over colour for `in_channels=1` (same response to grey replicated
    into three channels).
    """

    def __init__(
        self, depth: int = 18, in_channels: int = 1, weights_path: str | None = None
    ) -> None:
        super().__init__()
        if depth not in _LAYERS:
            raise MulvprlError(f"depth={depth}: expected one of {sorted(_LAYERS)}")
        self.depth = depth
        self.conv1 = nn.Conv2d(in_channels, 64, 7, stride=2, padding=3, bias=False)
        self.bn1 = nn.BatchNorm2d(64)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(3, stride=2, padding=1)
        channels = 64
        for i, (blocks, width) in enumerate(zip(_LAYERS[depth], (64, 128, 256, 512), strict=True)):
            stride = 1 if i == 0 else 2
            layer = [BasicBlock(channels, width, stride)]
            layer += [BasicBlock(width, width, 1) for _ in range(blocks - 1)]
            self.add_module(f"layer{i + 1}", nn.Sequential(*layer))
            channels = width
        self.avgpool = nn.AdaptiveAvgPool2d(1)
        self.out_dim = 512
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
        if weights_path is not None:
            self.load_weights(weights_path)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.run_segment(
            self.stem,
            x,
            checkpointed=partial(conv_bn_relu_pool, self.conv1, self.bn1, self.maxpool),
        )
        for layer in (self.layer1, self.layer2, self.layer3, self.layer4):
            for block in layer:
                x = self.run_segment(block, x)
        return self.avgpool(x).flatten(1)

    def stem(self, x: torch.Tensor) -> torch.Tensor:
        return self.maxpool(self.relu(self.bn1(self.conv1(x))))

    def load_weights(self, path: str) -> None:
        """Load a local state dict with strict key and shape checks (see the class docstring)."""
        if not Path(path).is_file():
            raise CheckpointError(f"{path}: ResNet weights file not found")
        try:
            state = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as err:
            raise CheckpointError(f"{path}: not a readable torch state dict ({err})") from err
        if not isinstance(state, dict):
            raise CheckpointError(f"{path}: expected a state dict, got {type(state).__name__}")
        state = {k: v for k, v in state.items() if not k.startswith("fc.")}
        conv1 = state.get("conv1.weight")
        if conv1 is not None and conv1.shape[1] == 3 and self.conv1.in_channels == 1:
            state["conv1.weight"] = conv1.sum(dim=1, keepdim=True)
        own = self.state_dict()
        missing, unexpected = sorted(own.keys() - state.keys()), sorted(state.keys() - own.keys())
        if missing or unexpected:
            raise CheckpointError(
                f"{path}: keys do not match ResNet{self.depth}; "
                f"missing {missing[:3]}, unexpected {unexpected[:3]}"
            )
        wrong = [k for k, v in state.items() if v.shape != own[k].shape]
        if wrong:
            raise CheckpointError(
                f"{path}: {wrong[0]} has shape {tuple(state[wrong[0]].shape)}, "
                f"expected {tuple(own[wrong[0]].shape)} (depth or in_channels differ)"
            )
        self.load_state_dict(state, strict=True)
