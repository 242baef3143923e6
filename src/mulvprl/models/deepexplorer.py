"""DeepExplorer (He et al. 2023) adapted to steering regression, as the paper retrains it.

An encoder gives z_t per frame, a temporal model and a predictor give the prospective z'_{t+1},
and a head regresses steering from [z_t ⊕ z'_{t+1}]. Training adds MSE(z'_{t+1}, Enc(x_{t+1})).
"""

from __future__ import annotations

import torch
from torch import nn

from mulvprl.models.sequence import encode_frames
from mulvprl.models.streaming import StreamParts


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
        return ("steer",)

    def forward(
        self, frames: torch.Tensor, future: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """{"steer": (B,), "predicted": z'_{t+1} (B, D)} and, given the future frame,
        "future": its embedding Enc(x_{t+1}) (B, D), from the same encoder pass."""
        b, t = frames.shape[:2]
        if future is None:
            embedded = encode_frames(self.encoder, frames)
        else:
            everything = self.encoder(torch.cat([frames.flatten(0, 1), future], dim=0))
            observed, future_embedding = everything.split([b * t, b], dim=0)
            embedded = observed.unflatten(0, (b, t))
        out = self.from_embeddings(embedded)
        if future is not None:
            out["future"] = future_embedding
        return out

    def from_embeddings(self, embedded: torch.Tensor) -> dict[str, torch.Tensor]:
        """(B, T, D) frame embeddings → {"steer": (B,), "predicted": z'_{t+1} (B, D)}."""
        predicted = self.predictor(self.temporal(embedded))
        return {"steer": self.head(embedded[:, -1], predicted), "predicted": predicted}

    def stream_parts(self) -> StreamParts:
        """The encoder per frame, the rest (`from_embeddings`) on the window."""
        return StreamParts(self.encoder, self.from_embeddings)

    def l2_kernels(self) -> list[nn.Parameter]:
        """The encoder's Keras-L2 kernels, if it has any (DeepExplorer_MulVPRL's ResNet8)."""
        return self.encoder.l2_kernels() if hasattr(self.encoder, "l2_kernels") else []
