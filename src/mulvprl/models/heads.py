"""Task heads and the one-stage network that puts them on a sequence encoder."""

from __future__ import annotations

import torch
from torch import nn

from mulvprl.errors import MulvprlError
from mulvprl.models.layers import KerasLinear
from mulvprl.models.streaming import StreamParts, stream_parts_of


class TaskHeads(nn.Module):
    """One Linear(in_dim, 1) per task: steering value for "steer", a *logit* for "coll".

    Takes either {task: features} (MulVPRL: each head on its own projection) or one tensor
    shared by all heads (DroNet, PilotNet, ...). Returns {task: (B,)}.
    """

    def __init__(self, in_dim: int = 128, tasks: tuple[str, ...] = ("steer", "coll")) -> None:
        super().__init__()
        if not tasks:
            raise MulvprlError("tasks: expected at least one task, e.g. 'steer' or 'coll'")
        self.heads = nn.ModuleDict({task: KerasLinear(in_dim, 1) for task in tasks})

    @property
    def tasks(self) -> tuple[str, ...]:
        """Task names, in head order."""
        return tuple(self.heads.keys())

    def forward(self, features: dict[str, torch.Tensor] | torch.Tensor) -> dict[str, torch.Tensor]:
        if isinstance(features, torch.Tensor):
            return {task: head(features).squeeze(-1) for task, head in self.heads.items()}
        missing = [task for task in self.heads if task not in features]
        if missing:
            raise MulvprlError(
                f"heads {missing}: no features for these tasks; got {list(features)}"
            )
        return {task: head(features[task]).squeeze(-1) for task, head in self.heads.items()}


class SupervisedNet(nn.Module):
    """A sequence encoder (B, T, C, H, W) → (B, D) with task heads: {task: (B,)} outputs."""

    def __init__(self, sequence_encoder: nn.Module, heads: TaskHeads) -> None:
        super().__init__()
        self.sequence_encoder = sequence_encoder
        self.heads = heads

    @property
    def tasks(self) -> tuple[str, ...]:
        """Task names of the heads."""
        return self.heads.tasks

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        return self.heads(self.sequence_encoder(frames))

    def stream_parts(self) -> StreamParts | None:
        """The sequence encoder's parts, then the heads (None if it cannot stream)."""
        parts = stream_parts_of(self.sequence_encoder)
        return None if parts is None else parts.then(self.heads)

    def l2_kernels(self) -> list[nn.Parameter]:
        """The encoder's Keras-L2 kernels, if it has any."""
        enc = self.sequence_encoder
        return enc.l2_kernels() if hasattr(enc, "l2_kernels") else []
