"""MulVPRL's prospective backbone: encoder → temporal model → one projector per task."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from mulvprl.errors import MulvprlError
from mulvprl.models.sequence import encode_frames
from mulvprl.models.streaming import StreamParts, stream_parts_of
from mulvprl.precision import at_least_float32


class ProspectiveBackbone(nn.Module):
    """Maps observed frames to L2-normalised prospective projections, one per task.

    The projections are compared (cosine similarity) with `embed_future` of the frame t+n in
    stage I, and feed the heads in stage II. `projectors` is keyed by task name ("steer",
    "coll"); an ablation drops a key, or sets it to None (what a config override can do).
    """

    def __init__(
        self, encoder: nn.Module, temporal: nn.Module, projectors: dict[str, nn.Module | None]
    ) -> None:
        super().__init__()
        projectors = {task: proj for task, proj in projectors.items() if proj is not None}
        if not projectors:
            raise MulvprlError("projectors: expected at least one task, e.g. 'steer' or 'coll'")
        self.encoder = encoder
        self.temporal = temporal
        self.projectors = nn.ModuleDict(projectors)

    @property
    def tasks(self) -> tuple[str, ...]:
        """Task names, in projector order."""
        return tuple(self.projectors.keys())

    def encode(self, frames: torch.Tensor) -> torch.Tensor:
        """(B, T, C, H, W) → (B, T, D), one encoder pass over all B·T frames."""
        return encode_frames(self.encoder, frames)

    def project(self, embeddings: torch.Tensor) -> dict[str, torch.Tensor]:
        """(B, T, D) frame embeddings → {task: (B, P)} L2-normalised projections of `c_t`.

        In float32 even under autocast: the GRU and projectors cost little, and the projections
        are what the contrastive losses compare at temperature τ.
        """
        with torch.autocast(embeddings.device.type, enabled=False):
            state = self.temporal(at_least_float32(embeddings))
            return {task: F.normalize(p(state), dim=-1) for task, p in self.projectors.items()}

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        return self.project(self.encode(frames))

    def stream_parts(self) -> StreamParts:
        """The encoder per frame, `project` on the window."""
        return StreamParts(self.encoder, self.project)

    def embed_future(self, future: torch.Tensor) -> torch.Tensor:
        """(B, C, H, W) future frame → (B, D) L2-normalised encoder embedding."""
        return F.normalize(at_least_float32(self.encoder(future)), dim=-1)

    def forward_with_future(
        self, frames: torch.Tensor, future: torch.Tensor
    ) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """Projections and future embedding from ONE encoder pass over all B·(T+1) frames.

        Faster than two passes, and in training mode BatchNorm sees the observed and the future
        frames together, as a Keras TimeDistributed encoder over the whole sequence does.
        """
        b, t = frames.shape[:2]
        everything = torch.cat([frames.flatten(0, 1), future], dim=0)
        embedded = self.encoder(everything)
        observed, future_embedding = embedded.split([b * t, b], dim=0)
        future_embedding = F.normalize(at_least_float32(future_embedding), dim=-1)
        return self.project(observed.unflatten(0, (b, t))), future_embedding

    def l2_kernels(self) -> list[nn.Parameter]:
        """The encoder's Keras-L2 kernels, if it has any."""
        return self.encoder.l2_kernels() if hasattr(self.encoder, "l2_kernels") else []


class ContrastiveEncoder(nn.Module):
    """A sequence encoder with named projection heads: the backbone of the two-view contrastive
    baselines (ACO's instance and action heads, DroNet+SupCR, ViViT+CL).

    `forward` gives the L2-normalised projections that stage I contrasts; `state` gives the
    sequence encoder's output, on which stage II fits its linear probe (projections discarded,
    as in MoCo / Rank-N-Contrast).
    """

    def __init__(self, sequence_encoder: nn.Module, projectors: dict[str, nn.Module]) -> None:
        super().__init__()
        if not projectors:
            raise MulvprlError("projectors: expected at least one projection head")
        self.sequence_encoder = sequence_encoder
        self.projectors = nn.ModuleDict(projectors)
        self.out_dim: int = sequence_encoder.out_dim

    def state(self, frames: torch.Tensor) -> torch.Tensor:
        """(B, T, C, H, W) → (B, D) features of the sequence."""
        return self.sequence_encoder(frames)

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        state = self.state(frames)
        return {name: F.normalize(proj(state), dim=-1) for name, proj in self.projectors.items()}

    def state_stream_parts(self) -> StreamParts | None:
        """How `state` streams (what a linear probe reads): the sequence encoder's parts, None
        for ViViT. The projections are only contrasted in stage I, never streamed."""
        return stream_parts_of(self.sequence_encoder)

    def l2_kernels(self) -> list[nn.Parameter]:
        """The sequence encoder's Keras-L2 kernels, if it has any."""
        enc = self.sequence_encoder
        return enc.l2_kernels() if hasattr(enc, "l2_kernels") else []
