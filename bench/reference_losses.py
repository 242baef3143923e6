"""Reference SupCR and SupCon in the style of the Rank-N-Contrast code: a loop over the positive
index j.

The ground truth of the loss tests (tests/losses) and of bench_losses; they need O(N³) memory for
autograd and are not meant for training.
"""

import torch
from torch import Tensor


def supcr_loss_reference(
    prospective: Tensor,
    future: Tensor,
    labels: Tensor,
    temperature: float,
    batch_size: int | None = None,
) -> Tensor:
    """Same value as `mulvprl.losses.supcr_loss`, computed with one (N, N) mask per positive j."""
    n = prospective.shape[0]
    if n == 0:
        return (prospective.sum() + future.sum()) * 0
    logits = prospective @ future.mT / temperature
    logits = logits.to(torch.promote_types(logits.dtype, torch.float32))
    y = labels.to(logits.dtype)
    label_diffs = (y[:, None] - y[None, :]).abs()
    loss = logits.new_zeros(())
    for j in range(n):
        pos_logits = logits[:, j]
        neg_mask = label_diffs >= label_diffs[:, j : j + 1]
        denominators = logits.masked_fill(~neg_mask, float("-inf")).logsumexp(dim=1)
        loss = loss + (denominators - pos_logits).sum()
    return loss / ((batch_size or n) * n)


def supcon_loss_reference(
    prospective: Tensor,
    future: Tensor,
    labels: Tensor,
    temperature: float,
    batch_size: int | None = None,
) -> Tensor:
    """Same value as `mulvprl.losses.supcon_loss`, with a loop over the positive index j."""
    n = prospective.shape[0]
    logits = prospective @ future.mT / temperature
    log_denominators = logits.logsumexp(dim=1)
    same = labels[:, None] == labels[None, :]
    loss = logits.new_zeros(())
    for j in range(n):
        mask = same[:, j]
        loss = loss + ((log_denominators - logits[:, j]) * mask / same.sum(1)).sum()
    return loss / (batch_size or n)
