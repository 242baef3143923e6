"""Stage-I contrastive losses: SupCR (Rank-N-Contrast) for steering, SupCon for collision, and
MulVPRL's stage-I loss that combines them.

Both contrast the prospective projections `p_i` of N sequences of one task with the future
embeddings `f_j` of the same N sequences, `s_ij = p_i·f_j / τ`, and are normalised as SPEC §2
prints them: `(1/B) Σ_i mean_j l_ij`, where B is the size of the mixed batch (default N).
"""

import torch
from torch import Tensor, nn

from mulvprl.errors import MulvprlError
from mulvprl.losses.schedules import BetaSchedule
from mulvprl.precision import at_least_float32
from mulvprl.tasks import COLL_KEY, STEER, STEER_KEY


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


class ProspectiveContrastiveLoss(nn.Module):
    """MulVPRL's stage-I loss (SPEC §2): SupCR of the steering projections + β·SupCon of the
    collision projections, each against the future embeddings of its own task's sequences.

    With one projector only (the ablations without ClsProj or RegProj) its term trains at weight
    1, and β is 1. `normalise_by_batch` divides by the mixed batch's size B, as SPEC §2 prints the
    sums; False gives each term a plain mean over its anchors.
    """

    def __init__(
        self, temperature: float, beta: BetaSchedule, normalise_by_batch: bool = True
    ) -> None:
        super().__init__()
        self.temperature = temperature
        self.beta = beta
        self.normalise_by_batch = normalise_by_batch

    def collision_weight(self, epoch: int | float, both_tasks: bool) -> float:
        """β at `epoch` (0-based) where both projectors are trained, else 1."""
        return self.beta(epoch) if both_tasks else 1.0

    def forward(
        self,
        projections: dict[str, Tensor],
        future: Tensor,
        labels: Tensor,
        task: Tensor,
        epoch: int | float,
        beta: float | None = None,
    ) -> dict[str, Tensor]:
        """{"loss", "supcr", "supcon", "beta"} (a term without its projector is left out) of the
        (B, D) projections {"steer", "coll"} and future embeddings of a mixed batch; β from the
        schedule at `epoch` unless given. "beta" is the weight applied, so that it is logged as
        trained."""
        batch_size = task.shape[0] if self.normalise_by_batch else None
        steer = task == STEER
        parts: dict[str, Tensor] = {}
        if STEER_KEY in projections:
            parts["supcr"] = supcr_loss(
                projections[STEER_KEY][steer],
                future[steer],
                labels[steer],
                self.temperature,
                batch_size,
            )
        if COLL_KEY in projections:
            parts["supcon"] = supcon_loss(
                projections[COLL_KEY][~steer],
                future[~steer],
                labels[~steer],
                self.temperature,
                batch_size,
            )
        if beta is None:
            beta = self.collision_weight(epoch, len(parts) == 2)
        parts["loss"] = parts.get("supcr", 0.0) + beta * parts.get("supcon", 0.0)
        parts["beta"] = torch.tensor(beta, device=task.device)
        return parts
