"""Supervised multi-task loss L_MulSL = MSE(steering) + β·BCE(collision), with DroNet hard mining.

Each term only sees the samples of its own task (the per-sample `task` flag, as DroNet masks).
"""

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from mulvprl.losses.schedules import BetaSchedule, HardMining
from mulvprl.precision import at_least_float32
from mulvprl.tasks import COLL, STEER


def _reduce(per_sample: Tensor, k: int | None) -> Tensor:
    """Mean over the samples, or DroNet's hard mining (its utils.py): the sum of the min(k, n)
    largest divided by k, not by min(k, n), so a task with fewer than k samples in the batch
    weighs n/k of its mean."""
    n = per_sample.shape[0]
    if n == 0:
        return per_sample.sum() * 0
    if k is None:
        return per_sample.mean()
    if k <= 0:
        raise ValueError(f"hard-mining k must be a positive integer, got {k}")
    return per_sample.topk(min(k, n)).values.sum() / k


def _flat(pred: Tensor, labels: Tensor, name: str) -> Tensor:
    if pred.numel() != labels.numel():
        raise ValueError(
            f"{name} {tuple(pred.shape)} must hold one value per label ({labels.numel()})"
        )
    # float32 even under autocast: a bfloat16 squared error keeps only 3 significant digits.
    return at_least_float32(pred.reshape(labels.shape))


def mulsl_loss(
    steer_pred: Tensor | None,
    coll_logit: Tensor | None,
    labels: Tensor,
    task: Tensor,
    beta: float,
    k_steer: int | None = None,
    k_coll: int | None = None,
) -> dict[str, Tensor]:
    """Returns {"loss", "mse", "bce"}; a head passed as None drops its term and its key.

    `steer_pred` and `coll_logit` are (B,) or (B, 1) over the whole mixed batch; `labels` (B,) holds
    steering values or 0/1 collision labels, `task` (B,) 0 = steering, 1 = collision. A task absent
    from the batch gives a zero term that still has a grad_fn. The formula is kept literally for
    collision-only systems too (loss = β·bce), so those pass beta=1.0.
    """
    if steer_pred is None and coll_logit is None:
        raise ValueError("mulsl_loss needs steer_pred, coll_logit or both")
    out: dict[str, Tensor] = {}
    if steer_pred is not None:
        pred = _flat(steer_pred, labels, "steer_pred")
        mask = task == STEER
        err = (pred[mask] - labels[mask].to(pred.dtype)).square()
        out["mse"] = _reduce(err, k_steer)
    if coll_logit is not None:
        logit = _flat(coll_logit, labels, "coll_logit")
        mask = task == COLL
        bce = F.binary_cross_entropy_with_logits(
            logit[mask], labels[mask].to(logit.dtype), reduction="none"
        )
        out["bce"] = _reduce(bce, k_coll)
    out["loss"] = out.get("mse", 0) + beta * out.get("bce", 0)
    return out


class MulSLLoss(nn.Module):
    """L_MulSL with its epoch schedules: what every supervised stage trains with.

    `beta` is the collision weight's `BetaSchedule`, applied where both heads are trained (one
    head trains at weight 1; `None` weights both tasks 1). `hard_mining` turns on DroNet's k
    schedule (`HardMining`), computed from the size of the batch at hand.
    """

    def __init__(
        self, beta: BetaSchedule | None = None, hard_mining: HardMining | None = None
    ) -> None:
        super().__init__()
        self.beta = beta
        self.hard_mining = hard_mining

    def collision_weight(self, epoch: int | float, both_tasks: bool) -> float:
        """β at `epoch` (0-based) where both tasks are trained, else 1."""
        if self.beta is None or not both_tasks:
            return 1.0
        return self.beta(epoch)

    def forward(
        self,
        steer_pred: Tensor | None,
        coll_logit: Tensor | None,
        labels: Tensor,
        task: Tensor,
        epoch: int | float,
    ) -> dict[str, Tensor]:
        """`mulsl_loss` at `epoch` (0-based), see there for the shapes and keys, and "beta": the
        collision weight applied, so that it is logged as trained."""
        beta = self.collision_weight(epoch, steer_pred is not None and coll_logit is not None)
        k_steer = k_coll = None
        if self.hard_mining is not None:
            k_steer, k_coll = self.hard_mining.k(epoch, labels.shape[0])
        out = mulsl_loss(steer_pred, coll_logit, labels, task, beta, k_steer, k_coll)
        out["beta"] = torch.tensor(beta, device=labels.device)
        return out
