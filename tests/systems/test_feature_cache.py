"""Stage II's feature cache: the frozen backbone runs once per sample, and training with the cache
ends where training without it does."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import lightning.pytorch as pl
import pytest
import torch
from shared import TINY_SIZE
from torch import nn
from torch.utils.data import DataLoader, Dataset

from mulvprl.datamodules import NavigationDataModule
from mulvprl.lightning_modules import SupervisedStage
from mulvprl.lightning_modules.feature_cache import FeatureCache
from mulvprl.models import TaskHeads

SAMPLES, BATCH = 24, 6


def test_lookup_computes_batches_with_unseen_samples_and_stores_those() -> None:
    cache = FeatureCache()
    table = torch.arange(40.0).reshape(20, 2)
    computed: list[list[int]] = []

    def lookup(samples: list[int]) -> torch.Tensor:
        def compute() -> torch.Tensor:
            computed.append(samples)
            return table[samples]

        return cache.lookup(torch.tensor(samples), compute)

    torch.testing.assert_close(lookup([3, 1]), table[[3, 1]])
    torch.testing.assert_close(lookup([1, 17, 3]), table[[1, 17, 3]])  # grows past 4 entries
    torch.testing.assert_close(lookup([17, 3, 1]), table[[17, 3, 1]])
    torch.testing.assert_close(lookup([17]), table[[17]])
    assert computed == [[3, 1], [1, 17, 3]]
    cache.clear()
    lookup([1])
    assert computed[-1] == [1]


def test_dict_features_keep_their_keys() -> None:
    cache = FeatureCache()
    steer, coll = torch.rand(5, 3), torch.rand(5, 2)

    def compute(index: torch.Tensor) -> dict[str, torch.Tensor]:
        return {"steer": steer[index], "coll": coll[index]}

    for index in (torch.tensor([0, 4]), torch.tensor([4, 2])):
        cache.lookup(index, partial(compute, index))
    both = torch.tensor([4, 2, 0])
    out = cache.lookup(both, lambda: pytest.fail("all three are stored"))
    torch.testing.assert_close(out["steer"], steer[both])
    torch.testing.assert_close(out["coll"], coll[both])


class Sequences(Dataset):
    """Fixed random frame sequences with steering and collision labels, as dict samples."""

    def __init__(self) -> None:
        g = torch.Generator().manual_seed(0)
        self.frames = torch.rand(SAMPLES, 2, 1, 8, 8, generator=g)
        self.task = torch.arange(SAMPLES) % 2
        self.label = torch.where(self.task == 0, torch.rand(SAMPLES, generator=g) - 0.5, 1.0)
        self.label[1::4] = 0.0

    def __len__(self) -> int:
        return SAMPLES

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        return {
            "frames": self.frames[i],
            "label": self.label[i],
            "task": self.task[i],
            "sample": torch.tensor(i),
        }


class CountingBackbone(nn.Module):
    """A small frozen backbone with BatchNorm and dropout (fixed in eval mode) that counts the
    sequences it encodes."""

    def __init__(self, in_features: int = 128) -> None:
        super().__init__()
        torch.manual_seed(0)
        self.net = nn.Sequential(
            nn.Flatten(1),
            nn.Linear(in_features, 16),
            nn.BatchNorm1d(16),
            nn.Dropout(0.5),
            nn.Tanh(),
        )
        self.net[2].running_mean.uniform_(-0.1, 0.1)
        self.encoded = 0

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        self.encoded += len(frames)
        z = self.net(frames)
        return {"steer": z[:, :8], "coll": z[:, 8:]}


def trainer(epochs: int) -> pl.Trainer:
    return pl.Trainer(
        max_epochs=epochs,
        accelerator="cpu",
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        num_sanity_val_steps=0,
    )


def stage_two(cache_features: bool, in_features: int = 128) -> SupervisedStage:
    torch.manual_seed(1)
    stage = SupervisedStage(
        CountingBackbone(in_features),
        TaskHeads(8),
        optimizer=partial(torch.optim.Adam, lr=0.05),
        cache_features=cache_features,
    )
    stage.initial_heads = {k: v.clone() for k, v in stage.heads.state_dict().items()}
    return stage


def fit(cache_features: bool, epochs: int = 3) -> SupervisedStage:
    """Plain DataLoaders (no `float_batches`): the cache fills batch by batch."""
    stage = stage_two(cache_features)
    loader = partial(DataLoader, Sequences(), batch_size=BATCH, num_workers=0)
    trainer(epochs).fit(
        stage,
        loader(shuffle=True, generator=torch.Generator().manual_seed(0)),
        loader(shuffle=False),
    )
    return stage


def test_cached_stage_two_trains_like_the_uncached_one_and_encodes_each_sample_once() -> None:
    epochs = 3
    cached, plain = fit(True, epochs), fit(False, epochs)
    # Uncached: every training and validation batch runs the backbone; cached: once per sample of
    # each split (the validation set is the same 24 sequences, cached separately).
    assert plain.backbone.encoded == epochs * 2 * SAMPLES
    assert cached.backbone.encoded == 2 * SAMPLES
    for (name, a), (_, b) in zip(
        cached.heads.state_dict().items(), plain.heads.state_dict().items(), strict=True
    ):
        torch.testing.assert_close(a, b, msg=name)
    assert not torch.equal(
        cached.heads.state_dict()["heads.steer.weight"], cached.initial_heads["heads.steer.weight"]
    )


def test_a_backbone_that_trains_is_never_cached() -> None:
    stage = SupervisedStage(
        CountingBackbone(), TaskHeads(8), optimizer=torch.optim.Adam, freeze_backbone=False
    )
    assert not stage.cache_features


def test_with_the_datamodule_the_training_set_is_encoded_once_before_the_first_epoch(
    tiny_sim_root: Path, tmp_path: Path
) -> None:
    def datamodule() -> NavigationDataModule:
        return NavigationDataModule(
            root=str(tiny_sim_root),
            name="sim",
            width=TINY_SIZE[0],
            height=TINY_SIZE[1],
            history=1,
            step=1,
            future=False,
            batch_size=4,
            cache_dir=str(tmp_path),
        )

    features = 2 * TINY_SIZE[0] * TINY_SIZE[1]
    stages = {}
    for cached in (True, False):
        stages[cached] = stage_two(cached, features)
        dm = datamodule()
        trainer(3).fit(stages[cached], datamodule=dm)
    sizes = {split: len(dm.datasets[split]) for split in ("training", "validation")}
    assert stages[True].backbone.encoded == sizes["training"] + sizes["validation"]
    assert stages[False].backbone.encoded > 2 * stages[True].backbone.encoded
    for (name, a), (_, b) in zip(
        stages[True].heads.state_dict().items(),
        stages[False].heads.state_dict().items(),
        strict=True,
    ):
        torch.testing.assert_close(a, b, msg=name)
