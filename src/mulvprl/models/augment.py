"""Random views of frame sequences: the two-view contrastive baselines (ACO, SupCR, ViViT+CL)
and DroNet+SL's training augmentation."""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


class ViewAugment(nn.Module):
    """Random shift, rotation, brightness and contrast, drawn per sequence and applied alike to
    all its frames: (B, T, C, H, W) in [0, 1] → same shape, in [0, 1]. Also DroNet+SL's training
    augmentation (its Keras `ImageDataGenerator`: rotation 0.2°, shifts 20 %, 'nearest' fill as
    the border padding here, bilinear).

    No horizontal flip (it would negate the steering label) and no crop-resize (the framework
    keeps one input size); DroNet's own augmentation is shifts and small rotations. `shift` is
    a fraction of the image size, `rotation` in degrees, `brightness` an additive and `contrast`
    a relative amplitude, each drawn uniformly in [−a, a].
    """

    def __init__(
        self,
        shift: float = 0.1,
        rotation: float = 5.0,
        brightness: float = 0.2,
        contrast: float = 0.2,
    ) -> None:
        super().__init__()
        self.shift, self.rotation = shift, rotation
        self.brightness, self.contrast = brightness, contrast

    def forward(
        self, frames: torch.Tensor, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        """`generator` (CPU) makes the draws repeatable, e.g. for a comparable validation loss."""
        b, t = frames.shape[:2]
        u = torch.rand(b, 5, generator=generator).to(frames.device, frames.dtype) * 2 - 1
        theta = self.affine(u).repeat_interleave(t, dim=0)
        flat = frames.flatten(0, 1)
        grid = F.affine_grid(theta, list(flat.shape), align_corners=False)
        out = F.grid_sample(flat, grid, padding_mode="border", align_corners=False)
        out = out.unflatten(0, (b, t))
        if self.brightness == 0 and self.contrast == 0:
            return out  # geometric only (DroNet's augmentation)
        gain = (1 + self.contrast * u[:, 3]).view(b, 1, 1, 1, 1)
        offset = (self.brightness * u[:, 4]).view(b, 1, 1, 1, 1)
        mean = out.mean(dim=(1, 2, 3, 4), keepdim=True)
        return ((out - mean) * gain + mean + offset).clamp(0.0, 1.0)

    def affine(self, u: torch.Tensor) -> torch.Tensor:
        """(B, 2, 3) `affine_grid` matrices from (B, ≥3) draws in [−1, 1]: rotation by
        u₀·`rotation` degrees, shift by (u₁, u₂)·`shift` of the width and height."""
        angle = u[:, 0] * math.radians(self.rotation)
        cos, sin = angle.cos(), angle.sin()
        # affine_grid works in [-1, 1] coordinates: a shift of f·size is 2f.
        return torch.stack(
            [
                torch.stack([cos, -sin, 2 * self.shift * u[:, 1]], dim=1),
                torch.stack([sin, cos, 2 * self.shift * u[:, 2]], dim=1),
            ],
            dim=1,
        )
