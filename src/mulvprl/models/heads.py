"""Task heads: one output per task on the features of a backbone."""

from __future__ import annotations

import torch
from torch import nn

from mulvprl.errors import MulvprlError
from mulvprl.models.layers import KerasLinear
from mulvprl.tasks import COLL_KEY, STEER_KEY


class TaskHeads(nn.Module):
    """One Linear(in_dim, 1) per task: steering value for "steer", a *logit* for "coll".

    Takes either {task: features} (MulVPRL: each head on its own projection) or one tensor
    shared by all heads (DroNet, PilotNet, ...). Returns {task: (B,)}.
    """

    def __init__(self, in_dim: int = 128, tasks: tuple[str, ...] = (STEER_KEY, COLL_KEY)) -> None:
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
