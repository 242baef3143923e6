"""What every stage shares: the training step, the optimiser (Adam, Keras L2 on 3×3 kernels,
inverse-time decay), and for stages that output a policy, its evaluation with the paper's
metrics."""

from __future__ import annotations

from collections.abc import Callable, Iterable

import lightning.pytorch as pl
import torch

from mulvprl.errors import MulvprlError
from mulvprl.metrics import NavigationMetrics
from mulvprl.models import keras_l2_to_weight_decay, weight_decay_groups
from mulvprl.optim import keras_inverse_time_decay
from mulvprl.tasks import TESTING, VALIDATION

OptimizerFactory = Callable[[Iterable], torch.optim.Optimizer]
SchedulerFactory = Callable[[torch.optim.Optimizer], torch.optim.lr_scheduler.LRScheduler]


class StageModule(pl.LightningModule):
    """Base of all stages: one `training_step` over the stage's `training_loss`, and the optimiser
    over the trainable parameters, with the Keras L2 `l2` on the kernels its parts name
    (`l2_kernels()`), and `lr_decay` applied every step; or, instead of the Keras decay, a
    `scheduler` stepped every epoch (DeepExplorer's StepLR)."""

    def __init__(
        self,
        optimizer: OptimizerFactory,
        lr_decay: float = 0.0,
        l2: float = 0.0,
        scheduler: SchedulerFactory | None = None,
    ) -> None:
        super().__init__()
        if scheduler is not None and lr_decay:
            raise MulvprlError(
                f"lr_decay={lr_decay} and a scheduler: expected one learning-rate schedule"
            )
        self.optimizer_factory = optimizer
        self.lr_decay = lr_decay
        self.l2 = l2
        self.scheduler_factory = scheduler

    def training_loss(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor] | None:
        """{"loss", its parts, and the weights applied} of one batch; None to skip the batch."""
        raise NotImplementedError

    def training_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> torch.Tensor | None:
        # Everything the loss returns is logged, so the logged weights are those trained with.
        parts = self.training_loss(batch)
        if parts is None:  # Lightning skips the step
            return None
        batch_size = len(batch["task"])
        # The loss on the progress bar (each step's), its parts and weights in the loggers only.
        self.log("train/loss", parts["loss"], batch_size=batch_size, prog_bar=True)
        others = {f"train/{k}": v for k, v in parts.items() if k != "loss"}
        self.log_dict(others, batch_size=batch_size)
        return parts["loss"]

    def configure_optimizers(self) -> dict:
        kernels = [
            p for part in self.children() if hasattr(part, "l2_kernels") for p in part.l2_kernels()
        ]
        groups = weight_decay_groups(self, kernels, keras_l2_to_weight_decay(self.l2))
        optimizer = self.optimizer_factory(groups)
        if self.scheduler_factory is not None:
            schedule = {"scheduler": self.scheduler_factory(optimizer), "interval": "epoch"}
        else:
            schedule = {
                "scheduler": keras_inverse_time_decay(optimizer, self.lr_decay),
                "interval": "step",
            }
        return {"optimizer": optimizer, "lr_scheduler": schedule}


class PolicyStage(StageModule):
    """A stage whose `forward(frames)` is the policy, {task: (B,)} (steering value, collision
    logit), validated and tested with `NavigationMetrics` over the tasks it predicts.

    Validation and test report the loss over the whole split with both tasks weighted 1, so that
    val/loss is comparable across epochs (checkpoint selection), plus the paper's metrics.
    """

    def __init__(
        self,
        tasks: tuple[str, ...],
        optimizer: OptimizerFactory,
        lr_decay: float = 0.0,
        l2: float = 0.0,
        scheduler: SchedulerFactory | None = None,
    ) -> None:
        super().__init__(optimizer=optimizer, lr_decay=lr_decay, l2=l2, scheduler=scheduler)
        self.metrics = NavigationMetrics(tuple(tasks))

    def validation_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> None:
        self.metrics.update(self(batch["frames"]), batch)

    def test_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> None:
        self.metrics.update(self(batch["frames"]), batch)

    def on_validation_epoch_start(self) -> None:
        self.set_metric_references(VALIDATION)

    def on_test_epoch_start(self) -> None:
        self.set_metric_references(TESTING)

    def set_metric_references(self, split: str) -> None:
        """The training references, and the split's distances ahead where the datamodule knows
        them (simulator data: the free-space false alarms)."""
        datamodule = getattr(self.trainer, "datamodule", None)
        if datamodule is not None and hasattr(datamodule, "train_label_stats"):
            stats = datamodule.train_label_stats()
            self.metrics.set_references(stats["steer_mean"], stats["coll_majority"])
        distance_ahead = getattr(datamodule, "distance_ahead", None)
        self.metrics.set_distance_ahead(distance_ahead(split) if distance_ahead else None)
        self.metrics.reset()

    def on_validation_epoch_end(self) -> None:
        self.log_metrics("val")

    def on_test_epoch_end(self) -> None:
        self.log_metrics("test")

    def log_metrics(self, split: str) -> None:
        self.log_dict({f"{split}/{k}": v for k, v in self.metrics.compute().items()})
        self.metrics.reset()
