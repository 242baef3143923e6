"""One stage-I step on `devices` CPU processes; rank 0 saves the loss and the gradients.

Run by test_ddp.py as a script (Lightning's DDP launcher re-executes it for every rank). The
backbone has no BatchNorm and no dropout, whose per-process statistics and masks would differ
from one process by design; what is compared is the gathered contrastive loss itself.
"""

import sys
from functools import partial

import lightning.pytorch as pl
import numpy as np
import torch
from torch import nn
from torch.utils.data import DataLoader

from mulvprl.datamodules import SeededBatchSampler
from mulvprl.lightning_modules import ProspectiveStage
from mulvprl.losses import BetaSchedule, ProspectiveContrastiveLoss
from mulvprl.models import GRUTemporal, ProspectiveBackbone

GLOBAL_BATCH, H, W = 8, 6, 8


class Fixed(pl.LightningDataModule):
    def __init__(self) -> None:
        super().__init__()
        g = torch.Generator().manual_seed(0)
        n = 32
        self.frames = torch.rand(n, 3, 1, H, W, generator=g)
        self.future = torch.rand(n, 1, H, W, generator=g)
        self.task = torch.tensor([0, 1] * (n // 2))
        steer = torch.round(torch.rand(n, generator=g) * 8) / 4 - 1  # ties on purpose
        self.label = torch.where(self.task == 0, steer, (torch.rand(n, generator=g) > 0.5).float())

    def train_dataloader(self) -> DataLoader:
        world, rank = self.trainer.world_size, self.trainer.global_rank
        sampler = SeededBatchSampler(
            self.task.numpy(), GLOBAL_BATCH // world, seed=3, num_replicas=world, rank=rank
        )
        return DataLoader(range(len(self.task)), batch_sampler=sampler, collate_fn=self.collate)

    def collate(self, indices: list[int]) -> dict[str, torch.Tensor]:
        i = torch.tensor(indices)
        return {
            "frames": self.frames[i],
            "future": self.future[i],
            "label": self.label[i],
            "task": self.task[i],
        }


class Record(pl.Callback):
    def __init__(self, out: str) -> None:
        self.out, self.loss = out, None

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        self.loss = outputs["loss"].item()

    def on_before_optimizer_step(self, trainer, pl_module, optimizer) -> None:
        if trainer.global_rank == 0:  # gradients are already averaged across processes here
            grads = {
                n: p.grad.clone() for n, p in pl_module.named_parameters() if p.grad is not None
            }
            self.grads = grads

    def on_train_end(self, trainer, pl_module) -> None:
        if trainer.global_rank == 0:
            torch.save({"loss": self.loss, "grads": self.grads}, self.out)


def main(devices: int, out: str) -> None:
    torch.manual_seed(0)
    encoder = nn.Sequential(nn.Flatten(), nn.Linear(H * W, 16))
    backbone = ProspectiveBackbone(
        encoder, GRUTemporal(16, 16), {"steer": nn.Linear(16, 16), "coll": nn.Linear(16, 16)}
    )
    module = ProspectiveStage(
        backbone,
        optimizer=partial(torch.optim.SGD, lr=0.0),
        loss=ProspectiveContrastiveLoss(temperature=0.5, beta=BetaSchedule(decay=1.0, epoch0=-1.0)),
    )
    trainer = pl.Trainer(
        accelerator="cpu",
        devices=devices,
        strategy="ddp" if devices > 1 else "auto",
        max_steps=1,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        use_distributed_sampler=False,
        callbacks=[Record(out)],
    )
    trainer.fit(module, datamodule=Fixed())


if __name__ == "__main__":
    np.seterr(all="raise")
    main(int(sys.argv[1]), sys.argv[2])
