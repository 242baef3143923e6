"""Stage I of the steering-only contrastive baselines: two augmented views of each steering
sequence, contrasted by the method's loss (ACO+CL: `ACOLoss`, DroNet+SupCR: `SupCRViewLoss`,
ViViT+CL: `PositivenessLoss`)."""

from __future__ import annotations

from collections.abc import Callable

import torch
import torchmetrics as tm

from mulvprl.lightning_modules.base import OptimizerFactory, StageModule
from mulvprl.models import ContrastiveEncoder, ViewAugment
from mulvprl.tasks import STEER

Views = dict[str, torch.Tensor]
# (anchor views, contrast views, the sequences' labels) -> {"loss", ...}: mulvprl.losses.ACOLoss,
# SupCRViewLoss, PositivenessLoss.
ViewLoss = Callable[[Views, Views, dict[str, torch.Tensor]], Views]


class TwoViewStage(StageModule):
    """Encodes two random views of the steering sequences of a batch in one pass and contrasts
    them with `loss`, symmetrised (each view is the anchor once; the parts are averaged).

    Collision samples are left out: these baselines predict steering only. Validation draws its
    views from a generator seeded by the batch index, so val/loss compares across epochs.
    """

    def __init__(
        self,
        backbone: ContrastiveEncoder,
        augment: ViewAugment,
        optimizer: OptimizerFactory,
        loss: ViewLoss,
        lr_decay: float = 0.0,
        l2: float = 0.0,
    ) -> None:
        super().__init__(optimizer=optimizer, lr_decay=lr_decay, l2=l2)
        self.save_hyperparameters(ignore=["backbone", "augment", "optimizer", "loss"])
        self.backbone = backbone
        self.augment = augment
        self.loss = loss
        self.val_loss = tm.MeanMetric()

    def training_loss(
        self, batch: dict[str, torch.Tensor], generator: torch.Generator | None = None
    ) -> Views | None:
        """Loss parts over the batch's steering sequences; None if it has fewer than two."""
        steer = batch["task"] == STEER
        n = int(steer.sum())
        if n < 2:
            return None
        frames = batch["frames"][steer]
        views = self.backbone(self.augment(torch.cat([frames, frames]), generator))
        a = {k: v[:n] for k, v in views.items()}
        b = {k: v[n:] for k, v in views.items()}
        own = {k: v[steer] for k, v in batch.items() if k in ("label", "label_seq")}
        ab, ba = self.loss(a, b, own), self.loss(b, a, own)
        return {k: (ab[k] + ba[k]) / 2 for k in ab}

    def validation_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> None:
        parts = self.training_loss(batch, torch.Generator().manual_seed(batch_idx))
        if parts is not None:
            self.val_loss.update(parts["loss"].detach(), weight=int((batch["task"] == STEER).sum()))
            parts = {k: v for k, v in parts.items() if k != "loss"}
            self.log_dict({f"val/{k}": v for k, v in parts.items()}, batch_size=len(batch["task"]))

    def on_validation_epoch_end(self) -> None:
        # A split (or a limit_val_batches prefix) without steering sequences still reports a
        # val/loss for checkpoint selection: infinity, never better than a real one.
        value = self.val_loss.compute() if self.val_loss.update_called else float("inf")
        self.log("val/loss", value, sync_dist=True)
        self.val_loss.reset()
