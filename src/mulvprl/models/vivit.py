"""A small factorised video ViT (Arnab et al. 2021, model 2), the backbone of ViViT+CL."""

from __future__ import annotations

import torch
from torch import nn

from mulvprl.errors import MulvprlError

POOLS = ("cls", "mean")


def _transformer(
    dim: int, depth: int, num_heads: int, mlp_dim: int, dropout: float
) -> nn.TransformerEncoder:
    layer = nn.TransformerEncoderLayer(
        dim, num_heads, mlp_dim, dropout, activation="gelu", batch_first=True, norm_first=True
    )
    return nn.TransformerEncoder(layer, depth, norm=nn.LayerNorm(dim), enable_nested_tensor=False)


class FactorisedViViT(nn.Module):
    """Spatial transformer per frame, then temporal transformer over the frame tokens.

    (B, T, C, H, W) → (B, dim), the temporal [CLS] token, or with `pool="mean"` the mean of the
    output tokens at both levels (ViViT allows either; trained from scratch on small data, the
    [CLS] outputs of different sequences start nearly identical, and a contrastive loss on them
    barely moves). Patches are `patch_size` squares; the border left over when H or W is not a
    multiple is dropped. At most `num_frames` frames.
    """

    def __init__(
        self,
        input_size: tuple[int, int],
        num_frames: int = 4,
        patch_size: int = 16,
        dim: int = 64,
        spatial_depth: int = 2,
        temporal_depth: int = 2,
        num_heads: int = 4,
        mlp_dim: int = 128,
        dropout: float = 0.0,
        in_channels: int = 1,
        pool: str = "cls",
    ) -> None:
        super().__init__()
        if pool not in POOLS:
            raise MulvprlError(f"pool={pool!r}: expected one of {POOLS}")
        self.pool = pool
        num_patches = (input_size[0] // patch_size) * (input_size[1] // patch_size)
        if num_patches == 0:
            raise MulvprlError(f"patch_size={patch_size}: larger than input_size {input_size}")
        self.num_frames = num_frames
        self.patch_embed = nn.Conv2d(in_channels, dim, patch_size, stride=patch_size)
        self.spatial_cls = nn.Parameter(torch.zeros(1, 1, dim))
        self.spatial_pos = nn.Parameter(torch.zeros(1, num_patches + 1, dim))
        self.spatial = _transformer(dim, spatial_depth, num_heads, mlp_dim, dropout)
        self.temporal_cls = nn.Parameter(torch.zeros(1, 1, dim))
        self.temporal_pos = nn.Parameter(torch.zeros(1, num_frames + 1, dim))
        self.temporal = _transformer(dim, temporal_depth, num_heads, mlp_dim, dropout)
        self.out_dim = dim
        for p in (self.spatial_cls, self.spatial_pos, self.temporal_cls, self.temporal_pos):
            nn.init.trunc_normal_(p, std=0.02)

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        b, t = frames.shape[:2]
        if t > self.num_frames:
            raise MulvprlError(f"num_frames={self.num_frames}: got sequences of {t} frames")
        patches = self.patch_embed(frames.flatten(0, 1)).flatten(2).transpose(1, 2)
        tokens = torch.cat([self.spatial_cls.expand(b * t, -1, -1), patches], dim=1)
        frame_tokens = self._pool(self.spatial(tokens + self.spatial_pos)).unflatten(0, (b, t))
        tokens = torch.cat([self.temporal_cls.expand(b, -1, -1), frame_tokens], dim=1)
        return self._pool(self.temporal(tokens + self.temporal_pos[:, : t + 1]))

    def stream_parts(self) -> None:
        """None: the spatial transformer's frame tokens are not exposed as a per-frame module
        (streaming them would need the encoder split into its own module, new checkpoint keys)."""
        return None

    def _pool(self, tokens: torch.Tensor) -> torch.Tensor:
        """(N, 1 + L, dim) transformer output → (N, dim)."""
        return tokens[:, 1:].mean(dim=1) if self.pool == "mean" else tokens[:, 0]
