"""DeepExplorer's supervised imitation learning (SIL), as the paper retrains it for steering."""

from __future__ import annotations

import torch

from mulvprl.lightning_modules.base import OptimizerFactory, PolicyStage, SchedulerFactory
from mulvprl.losses import DeepExplorerLoss
from mulvprl.models import DeepExplorerNet, StreamParts
from mulvprl.tasks import STEER


class ImitationStage(PolicyStage):
    """One stage, end to end, with `loss`, DeepExplorer's (`DeepExplorerLoss`): steering from every
    pair of consecutive observed frames and from [z_t ⊕ z'_{t+n}] on the steering samples, and
    the predicted embeddings of the later observed frames and of the batch's future frame over
    every sequence (predicting a frame needs no label). DeepExplorer+SIL and DeepExplorer_MulVPRL.
    """

    def __init__(
        self,
        network: DeepExplorerNet,
        optimizer: OptimizerFactory,
        loss: DeepExplorerLoss | None = None,
        lr_decay: float = 0.0,
        l2: float = 0.0,
        scheduler: SchedulerFactory | None = None,
    ) -> None:
        super().__init__(
            network.tasks, optimizer=optimizer, lr_decay=lr_decay, l2=l2, scheduler=scheduler
        )
        self.save_hyperparameters(ignore=["network", "optimizer", "loss", "scheduler"])
        self.network = network
        self.loss = DeepExplorerLoss() if loss is None else loss

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        """Steering value for each sequence of observed frames."""
        return {"steer": self.network(frames)["steer"]}

    def stream_parts(self) -> StreamParts:
        """The network's parts, keeping its steering output as `forward` does."""
        return self.network.stream_parts().then(lambda out: {"steer": out["steer"]})

    def training_loss(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """The loss and its parts ({"loss", "mse", "step_mse", "step_feature", "feature"})."""
        out = self.network(batch["frames"], batch["future"])
        steer = batch["task"] == STEER
        return self.loss(
            out["steer"][steer],
            batch["label"][steer],
            out["step_steer"][steer],
            # The steering of each pair's earlier frame: the action taken there.
            batch["label_seq"][steer, :-1],
            out["step_predicted"],
            out["step_observed"],
            out["predicted"],
            out["future"],
        )

    def training_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> torch.Tensor:
        parts = self.training_loss(batch)
        self.log_dict({f"train/{k}": v for k, v in parts.items()}, batch_size=len(batch["task"]))
        return parts["loss"]
