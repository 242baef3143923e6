"""Stage-I contrastive losses: SupCR (Rank-N-Contrast) for steering, SupCon for collision.

Both contrast the prospective projections `p_i` of N sequences of one task with the future
embeddings `f_j` of the same N sequences, `s_ij = p_i·f_j / τ`, and are normalised as SPEC §2
prints them: `(1/B) Σ_i mean_j l_ij`, where B is the size of the mixed batch (default N).
"""

import torch
from torch import Tensor, nn

from mulvprl.errors import MulvprlError
from mulvprl.precision import at_least_float32


def _check_pair(
    anchor: Tensor, contrast: Tensor, temperature: float, batch_size: int | None
) -> None:
    if anchor.ndim != 2 or anchor.shape != contrast.shape:
        raise ValueError(
            f"embeddings {tuple(anchor.shape)} and {tuple(contrast.shape)} must both be (N, D)"
        )
    if not temperature > 0:
        raise MulvprlError(f"loss temperature: expected a positive number, got {temperature}")
    if batch_size is not None and batch_size <= 0:
        raise MulvprlError(f"loss batch_size: expected a positive integer, got {batch_size}")


def _check_labels(anchor: Tensor, labels: Tensor) -> None:
    if labels.shape != anchor.shape[:1]:
        raise ValueError(f"labels {tuple(labels.shape)} must be ({anchor.shape[0]},)")


def _similarities(prospective: Tensor, future: Tensor, temperature: float) -> Tensor:
    """`s_ij` in float32 even under autocast: a bfloat16 product would err by ~0.4 % of 1/τ,
    enough to reorder the near-tied similarities the log-sum-exp compares."""
    with torch.autocast(prospective.device.type, enabled=False):
        return (at_least_float32(prospective) @ at_least_float32(future).mT) / temperature


def _empty(prospective: Tensor, future: Tensor) -> Tensor:
    """Zero that keeps a grad_fn, so a batch without this task still backpropagates."""
    return (prospective.sum() + future.sum()) * 0


def supcr_loss(
    prospective: Tensor,
    future: Tensor,
    labels: Tensor,
    temperature: float,
    batch_size: int | None = None,
) -> Tensor:
    """SupCR: `l_ij = -log(exp(s_ij) / Σ_{k: |y_i-y_k| ≥ |y_i-y_j|} exp(s_ik))`, all j incl. i.

    O(N² log N) time and O(N²) memory instead of the O(N³) mask of the Rank-N-Contrast code: each
    row's label distances are sorted, the similarities get a suffix log-cumsum-exp in that order,
    and `searchsorted` finds for each j the first k whose distance reaches `|y_i-y_j|` (ties
    included, since side="left").
    """
    _check_pair(prospective, future, temperature, batch_size)
    _check_labels(prospective, labels)
    n = prospective.shape[0]
    if n == 0:
        return _empty(prospective, future)
    s = _similarities(prospective, future, temperature)
    y = labels.to(s.dtype)
    dist = (y[:, None] - y[None, :]).abs()
    dist_sorted, order = dist.sort(dim=1)
    suffix_lse = s.gather(1, order).flip(1).logcumsumexp(1).flip(1)
    first = torch.searchsorted(dist_sorted, dist, side="left")
    return (suffix_lse.gather(1, first) - s).sum() / ((batch_size or n) * n)


def weighted_contrast_loss(
    anchor: Tensor,
    contrast: Tensor,
    weights: Tensor,
    temperature: float,
    batch_size: int | None = None,
) -> Tensor:
    """`(1/B) Σ_i −Σ_j w_ij log softmax_k(s_ik)_j / Σ_j w_ij`: SupCon's form with soft positives.

    SupCon (w = same label), ACO's action term (w = labels within ε) and the ViViT+CL
    positiveness weighting are all this loss; every row of `weights` needs a positive entry.
    """
    _check_pair(anchor, contrast, temperature, batch_size)
    n = anchor.shape[0]
    if weights.shape != (n, n):
        raise ValueError(f"weights {tuple(weights.shape)} must be ({n}, {n})")
    if n == 0:
        return _empty(anchor, contrast)
    s = _similarities(anchor, contrast, temperature)
    log_prob = s - s.logsumexp(dim=1, keepdim=True)
    w = weights.to(s.dtype)
    per_anchor = (w * log_prob).sum(1) / w.sum(1)
    return -per_anchor.sum() / (batch_size or n)


def supcon_loss(
    prospective: Tensor,
    future: Tensor,
    labels: Tensor,
    temperature: float,
    batch_size: int | None = None,
) -> Tensor:
    """SupCon with positives `P_i = {j : y_j = y_i}` (i included) and all N in the denominator."""
    _check_pair(prospective, future, temperature, batch_size)
    _check_labels(prospective, labels)
    positive = labels[:, None] == labels[None, :]
    return weighted_contrast_loss(prospective, future, positive, temperature, batch_size)


class SupCRLoss(nn.Module):
    """SupCR with a fixed τ; `normalise_by_batch=False` gives a plain mean over anchors."""

    def __init__(self, temperature: float, normalise_by_batch: bool = True) -> None:
        super().__init__()
        self.temperature = temperature
        self.normalise_by_batch = normalise_by_batch

    def forward(
        self, prospective: Tensor, future: Tensor, labels: Tensor, batch_size: int | None = None
    ) -> Tensor:
        """`batch_size` is the B of the mixed batch (ignored without `normalise_by_batch`)."""
        b = batch_size if self.normalise_by_batch else None
        return supcr_loss(prospective, future, labels, self.temperature, b)


class SupConLoss(nn.Module):
    """SupCon with a fixed τ; `normalise_by_batch=False` gives a plain mean over anchors."""

    def __init__(self, temperature: float, normalise_by_batch: bool = True) -> None:
        super().__init__()
        self.temperature = temperature
        self.normalise_by_batch = normalise_by_batch

    def forward(
        self, prospective: Tensor, future: Tensor, labels: Tensor, batch_size: int | None = None
    ) -> Tensor:
        """`batch_size` is the B of the mixed batch (ignored without `normalise_by_batch`)."""
        b = batch_size if self.normalise_by_batch else None
        return supcon_loss(prospective, future, labels, self.temperature, b)
