"""Stage I of MulVPRL (paper §4.1): SupCR on steering + β·SupCon on collision."""

from __future__ import annotations

import torch

from mulvprl.lightning_modules.base import OptimizerFactory, StageModule
from mulvprl.losses import ProspectiveContrastiveLoss
from mulvprl.models import ProspectiveBackbone


class ProspectiveStage(StageModule):
    """Trains encoder, temporal model and projectors so that the projection of the observed
    frames predicts the encoder embedding of the future frame, ranked by label (SupCR) or by
    class (SupCon), with `loss` (its temperature, β schedule and normalisation).
    """

    def __init__(
        self,
        backbone: ProspectiveBackbone,
        optimizer: OptimizerFactory,
        loss: ProspectiveContrastiveLoss,
        lr_decay: float = 0.0,
        l2: float = 0.0,
    ) -> None:
        super().__init__(optimizer=optimizer, lr_decay=lr_decay, l2=l2)
        self.save_hyperparameters(ignore=["backbone", "optimizer", "loss"])
        self.backbone = backbone
        self.loss = loss

    def training_loss(
        self, batch: dict[str, torch.Tensor], beta: float | None = None
    ) -> dict[str, torch.Tensor]:
        """The stage-I loss, its parts and β for one batch; β from the schedule unless given."""
        projections, future = self.backbone.forward_with_future(batch["frames"], batch["future"])
        projections, future, labels, task = self.gather(projections, future, batch)
        return self.loss(projections, future, labels, task, self.current_epoch, beta)

    def gather(
        self,
        projections: dict[str, torch.Tensor],
        future: torch.Tensor,
        batch: dict[str, torch.Tensor],
    ) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor, torch.Tensor]:
        """Embeddings and labels of the whole (multi-process) batch: negatives come from every rank,
        and gradients flow back to each rank's own samples."""
        labels, task = batch["label"], batch["task"]
        if self._trainer is None or self.trainer.world_size == 1:
            return projections, future, labels, task

        def flat(x: torch.Tensor, grads: bool) -> torch.Tensor:
            return self.all_gather(x, sync_grads=grads).flatten(0, 1)

        projections = {k: flat(v, True) for k, v in projections.items()}
        return projections, flat(future, True), flat(labels, False), flat(task, False)

    def validation_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> None:
        # Both tasks weighted 1: val/loss must not rise just because β grows, since it selects
        # the checkpoint that stage II starts from. That fixed β is not logged.
        parts = self.training_loss(batch, beta=1.0)
        del parts["beta"]
        self.log_dict(
            {f"val/{k}": v for k, v in parts.items()}, batch_size=len(batch["task"]), sync_dist=True
        )
