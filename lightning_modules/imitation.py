"""DeepExplorer's supervised imitation learning (SIL), as the paper retrains it for steering."""

from __future__ import annotations

import warnings

import torch

from mulvprl.lightning_modules.base import OptimizerFactory, PolicyStage, SchedulerFactory
from mulvprl.losses import DeepExplorerLoss
from mulvprl.models import DeepExplorerNet, StreamParts
from mulvprl.tasks import STEER, STEER_KEY

# What the backbone was called before every stage named it `backbone`: the run configs
# (`network:`) and state_dict keys (`network.`) of checkpoints written then.
OLD_NAME = "network"


class ImitationStage(PolicyStage):
    """One stage, end to end, with `loss`, DeepExplorer's (`DeepExplorerLoss`): steering from every
    pair of consecutive observed frames and from [z_t ⊕ z'_{t+n}] on the steering samples, and
    the predicted embeddings of the later observed frames and of the batch's future frame over
    every sequence (predicting a frame needs no label). DeepExplorer+SIL and DeepExplorer_MulVPRL.

    `network` is the deprecated name of `backbone`; weights saved under `network.` load too.
    """

    def __init__(
        self,
        backbone: DeepExplorerNet | None = None,
        *,
        optimizer: OptimizerFactory,
        loss: DeepExplorerLoss | None = None,
        lr_decay: float = 0.0,
        l2: float = 0.0,
        scheduler: SchedulerFactory | None = None,
        network: DeepExplorerNet | None = None,
    ) -> None:
        if network is not None:
            if backbone is not None:
                raise TypeError("ImitationStage: backbone and network (its old name) both given")
            warnings.warn(
                "ImitationStage(network=...) is deprecated: use backbone=", DeprecationWarning, 2
            )
            backbone = network
        if backbone is None:
            raise TypeError("ImitationStage: missing the backbone (a DeepExplorerNet)")
        super().__init__(
            backbone.tasks, optimizer=optimizer, lr_decay=lr_decay, l2=l2, scheduler=scheduler
        )
        self.save_hyperparameters(ignore=["backbone", "network", "optimizer", "loss", "scheduler"])
        self.backbone = backbone
        self.loss = DeepExplorerLoss() if loss is None else loss
        self._register_load_state_dict_pre_hook(_rename_old_keys)

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        """Steering value for each sequence of observed frames."""
        return {STEER_KEY: self.backbone(frames)[STEER_KEY]}

    def stream_parts(self) -> StreamParts:
        """The backbone's parts, keeping its steering output as `forward` does."""
        return self.backbone.stream_parts().then(lambda out: {STEER_KEY: out[STEER_KEY]})

    def training_loss(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """The loss and its parts ({"loss", "mse", "step_mse", "step_feature", "feature"})."""
        out = self.backbone(batch["frames"], batch["future"])
        steer = batch["task"] == STEER
        return self.loss(
            out[STEER_KEY][steer],
            batch["label"][steer],
            out["step_steer"][steer],
            # The steering of each pair's earlier frame: the action taken there.
            batch["label_seq"][steer, :-1],
            out["step_predicted"],
            out["step_observed"],
            out["predicted"],
            out["future"],
        )


def _rename_old_keys(state_dict: dict[str, torch.Tensor], prefix: str, *_: object) -> None:
    """Load-state-dict pre-hook: `network.*` (checkpoints before the rename) → `backbone.*`."""
    old = f"{prefix}{OLD_NAME}."
    for key in [k for k in state_dict if k.startswith(old)]:
        state_dict[f"{prefix}backbone.{key[len(old) :]}"] = state_dict.pop(key)
