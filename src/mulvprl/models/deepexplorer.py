"""DeepExplorer (He et al. 2023) adapted to steering regression, as the paper retrains it.

An encoder gives z_t per frame, a temporal model and a predictor give the prospective z'_{t+1},
and a head regresses steering from [z_t ⊕ z'_{t+1}]. Training also predicts every observed frame's
embedding from the state before it and regresses steering from every pair of consecutive observed
frames (`mulvprl.losses.deepexplorer_loss`).
"""

from __future__ import annotations

import torch
from torch import nn

from mulvprl.errors import MulvprlError
from mulvprl.models.sequence import encode_frames
from mulvprl.models.streaming import StreamParts
from mulvprl.tasks import STEER_KEY


class DeepExplorerHead(nn.Module):
    """Linear(2D, hidden) → ReLU → BatchNorm1d → Linear(hidden, 1) on [z_t ⊕ z'_{t+1}] → (B,)."""

    def __init__(self, feature_dim: int = 512, hidden_dim: int = 512) -> None:
        super().__init__()
        self.mlp = nn.Sequential(
            nn.Linear(2 * feature_dim, hidden_dim),
            nn.ReLU(),
            nn.BatchNorm1d(hidden_dim),
            nn.Linear(hidden_dim, 1),
        )

    def forward(self, current: torch.Tensor, predicted: torch.Tensor) -> torch.Tensor:
        return self.mlp(torch.cat([current, predicted], dim=-1)).squeeze(-1)


class DeepExplorerNet(nn.Module):
    """Encoder → temporal → predictor (z'_{t+1}) → head; also DeepExplorer_MulVPRL's wiring.

    DeepExplorer: ResNetEncoder(18) → LSTMTemporal(512, 512, 2) → Linear(512, 512) →
    DeepExplorerHead(512). DeepExplorer_MulVPRL: MulVPRLEncoder → GRUTemporal(128, 256) →
    Linear(256, 128) → DeepExplorerHead(128).
    """

    def __init__(
        self, encoder: nn.Module, temporal: nn.Module, predictor: nn.Module, head: nn.Module
    ) -> None:
        super().__init__()
        self.encoder = encoder
        self.temporal = temporal
        self.predictor = predictor
        self.head = head

    @property
    def tasks(self) -> tuple[str, ...]:
        """DeepExplorer predicts steering only."""
        return (STEER_KEY,)

    def forward(
        self, frames: torch.Tensor, future: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """{"steer": (B,), "predicted": z'_{t+n} (B, D)}; given the future frame (training), also
        what DeepExplorer's loss needs (`train/utils.py` of its code, for T observed frames):
        "future": Enc(x_{t+n}) (B, D), from the same encoder pass; "step_predicted" (B, T−1, D):
        the prediction of each later observed frame's embedding from the state before it,
        against "step_observed" (B, T−1, D), those embeddings; "step_steer" (B, T−1): the head on
        each pair of consecutive observed frames [z_i ⊕ z_{i+1}], the action taken at frame i."""
        b, t = frames.shape[:2]
        if future is not None and t < 2:
            raise MulvprlError(
                f"DeepExplorer training needs at least 2 observed frames, got {t} "
                "(data.history >= 1)"
            )
        if future is None:
            return self.from_embeddings(encode_frames(self.encoder, frames))
        everything = self.encoder(torch.cat([frames.flatten(0, 1), future], dim=0))
        observed, future_embedding = everything.split([b * t, b], dim=0)
        embedded = observed.unflatten(0, (b, t))
        every_step = self.predictor(self.temporal.steps(embedded))
        predicted = every_step[:, -1]
        pairs = self.head(embedded[:, :-1].flatten(0, 1), embedded[:, 1:].flatten(0, 1))
        return {
            STEER_KEY: self.head(embedded[:, -1], predicted),
            "predicted": predicted,
            "future": future_embedding,
            "step_predicted": every_step[:, :-1],
            "step_observed": embedded[:, 1:],
            "step_steer": pairs.unflatten(0, (b, t - 1)),
        }

    def from_embeddings(self, embedded: torch.Tensor) -> dict[str, torch.Tensor]:
        """(B, T, D) frame embeddings → {"steer": (B,), "predicted": z'_{t+1} (B, D)}."""
        predicted = self.predictor(self.temporal(embedded))
        return {STEER_KEY: self.head(embedded[:, -1], predicted), "predicted": predicted}

    def stream_parts(self) -> StreamParts:
        """The encoder per frame, the rest (`from_embeddings`) on the window."""
        return StreamParts(self.encoder, self.from_embeddings)

    def l2_kernels(self) -> list[nn.Parameter]:
        """The encoder's Keras-L2 kernels, if it has any (DeepExplorer_MulVPRL's ResNet8)."""
        return self.encoder.l2_kernels() if hasattr(self.encoder, "l2_kernels") else []
