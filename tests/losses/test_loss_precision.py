"""Losses compute in float32 under bfloat16 autocast (the default precision on CPUs and GPUs
with native bfloat16), whatever the dtype of the embeddings and predictions they get."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from mulvprl.losses import mulsl_loss, supcon_loss, supcr_loss


def embeddings(n: int = 32, d: int = 16) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    p = F.normalize(torch.randn(n, d, generator=g), dim=1)
    f = F.normalize(torch.randn(n, d, generator=g), dim=1)
    return p, f


@pytest.mark.parametrize("loss", [supcr_loss, supcon_loss])
def test_contrastive_losses_ignore_autocast(loss) -> None:
    p, f = embeddings()
    labels = (torch.arange(32) % 4).float()
    exact = loss(p, f, labels, 0.1)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        under_autocast = loss(p, f, labels, 0.1)
    assert under_autocast.dtype == torch.float32
    torch.testing.assert_close(under_autocast, exact, rtol=1e-6, atol=1e-6)


def test_mulsl_loss_of_bfloat16_predictions_is_float32() -> None:
    g = torch.Generator().manual_seed(0)
    steer = torch.randn(16, generator=g)
    labels = torch.where(torch.arange(16) % 2 == 0, torch.randn(16, generator=g), 1.0)
    task = torch.arange(16) % 2
    exact = mulsl_loss(steer.bfloat16().float(), steer, labels, task, beta=0.5)
    low = mulsl_loss(steer.bfloat16(), steer.bfloat16(), labels, task, beta=0.5)
    for key in ("loss", "mse", "bce"):
        assert low[key].dtype == torch.float32
        torch.testing.assert_close(low[key], exact[key])
