"""Supervised multi-task loss L_MulSL = MSE(steering) + β·BCE(collision), with DroNet hard mining.

Each term only sees the samples of its own task (the per-sample `task` flag, as DroNet masks).
"""

import torch.nn.functional as F
from torch import Tensor, nn

from mulvprl.losses.schedules import BetaSchedule, hard_mining_k
from mulvprl.precision import at_least_float32

# The `task` values of the batch contract (docs/ARCHITECTURE.md, mulvprl.datamodules.STEER/COLL).
_STEER = 0
_COLL = 1


def _reduce(per_sample: Tensor, k: int | None) -> Tensor:
    """Mean over the samples, or DroNet's hard mining: sum of the k largest divided by k."""
    n = per_sample.shape[0]
    if n == 0:
        return per_sample.sum() * 0
    if k is None:
        return per_sample.mean()
    if k <= 0:
        raise ValueError(f"hard-mining k must be a positive integer, got {k}")
    k = min(k, n)
    return per_sample.topk(k).values.sum() / k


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
        mask = task == _STEER
        err = (pred[mask] - labels[mask].to(pred.dtype)).square()
        out["mse"] = _reduce(err, k_steer)
    if coll_logit is not None:
        logit = _flat(coll_logit, labels, "coll_logit")
        mask = task == _COLL
        bce = F.binary_cross_entropy_with_logits(
            logit[mask], labels[mask].to(logit.dtype), reduction="none"
        )
        out["bce"] = _reduce(bce, k_coll)
    out["loss"] = out.get("mse", 0) + beta * out.get("bce", 0)
    return out


class MulSLLoss(nn.Module):
    """L_MulSL with its epoch schedules, so a config can describe it whole.

    `beta` is a fixed weight or a `BetaSchedule`; `hard_mining` turns on DroNet's k schedule
    (`hard_mining_k` with floors 10 and 5), computed from the size of the batch at hand.
    """

    def __init__(
        self,
        beta: BetaSchedule | float = 1.0,
        hard_mining: bool = False,
        mse_floor: int = 10,
        bce_floor: int = 5,
    ) -> None:
        super().__init__()
        self.beta = beta
        self.hard_mining = hard_mining
        self.mse_floor = mse_floor
        self.bce_floor = bce_floor

    def forward(
        self,
        steer_pred: Tensor | None,
        coll_logit: Tensor | None,
        labels: Tensor,
        task: Tensor,
        epoch: int | float,
    ) -> dict[str, Tensor]:
        """`mulsl_loss` at `epoch` (0-based); see there for the shapes and returned keys."""
        beta = self.beta(epoch) if callable(self.beta) else float(self.beta)
        k_steer = k_coll = None
        if self.hard_mining:
            b = labels.shape[0]
            k_steer = hard_mining_k(epoch, b, self.mse_floor)
            k_coll = hard_mining_k(epoch, b, self.bce_floor)
        return mulsl_loss(steer_pred, coll_logit, labels, task, beta, k_steer, k_coll)
