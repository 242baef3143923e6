"""`<stage>/best.ckpt`: one name and one file for the best checkpoint; a stage of an older mulvprl
(best.ckpt a hard link to `best-NNN.ckpt`) still resumes."""

from __future__ import annotations

import os
from pathlib import Path

import lightning.pytorch as pl
import pytest
import torch
from lightning.pytorch.callbacks import ModelCheckpoint
from lightning.pytorch.demos.boring_classes import BoringModel

from mulvprl import training
from mulvprl.errors import MulvprlError
from mulvprl.lightning_modules import BestCheckpoint

SCORES = [3.0, 1.0, 2.0, 0.5, 0.7]  # val/x per epoch; the best is epoch 1, then epoch 3


class ScriptedScore(BoringModel):
    def on_validation_epoch_end(self) -> None:
        self.log("val/x", SCORES[self.current_epoch])


class StableBestSeen(pl.Callback):
    """Records, at the start of every epoch, the epoch that best.ckpt holds."""

    def __init__(self, folder: Path) -> None:
        self.folder, self.seen = folder, []

    def on_train_epoch_start(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        if trainer.current_epoch > 0:
            self.seen.append(torch.load(self.folder / "best.ckpt", weights_only=True)["epoch"])


def test_best_ckpt_follows_every_new_best(tmp_path: Path) -> None:
    seen = StableBestSeen(tmp_path)
    best = BestCheckpoint(
        dirpath=str(tmp_path),
        monitor="val/x",
        save_top_k=1,
    )
    trainer = pl.Trainer(
        max_epochs=len(SCORES),
        limit_train_batches=1,
        limit_val_batches=1,
        callbacks=[best, seen],
        logger=False,
        enable_progress_bar=False,
        enable_model_summary=False,
    )
    trainer.fit(ScriptedScore())
    assert seen.seen == [0, 1, 1, 3]
    assert [p.name for p in tmp_path.iterdir()] == ["best.ckpt"]
    assert torch.load(tmp_path / "best.ckpt", weights_only=True)["epoch"] == 3


def test_without_a_monitor_best_ckpt_is_the_last_epoch(tmp_path: Path) -> None:
    """`stages.<stage>.monitor=null`: the stage keeps its last epoch, whatever val/x says."""
    seen = StableBestSeen(tmp_path)
    best = BestCheckpoint(
        dirpath=str(tmp_path),
        monitor=None,
        save_top_k=1,
    )
    trainer = pl.Trainer(
        max_epochs=len(SCORES),
        limit_train_batches=1,
        limit_val_batches=1,
        callbacks=[best, seen],
        logger=False,
        enable_progress_bar=False,
        enable_model_summary=False,
    )
    trainer.fit(ScriptedScore())
    assert seen.seen == [0, 1, 2, 3]
    assert [p.name for p in tmp_path.iterdir()] == ["best.ckpt"]
    assert torch.load(tmp_path / "best.ckpt", weights_only=True)["epoch"] == 4


def test_run_names_each_stages_best_as_best_ckpt(compose_train, tmp_path: Path) -> None:
    cfg = compose_train("debug=smoke", "report=false")
    run_dir = tmp_path / "run"
    metrics = training.train_stages(cfg, run_dir)
    for stage in ("contrastive", "head"):
        stable = run_dir / stage / "best.ckpt"
        checkpoints = sorted(p.name for p in (run_dir / stage).glob("*.ckpt"))
        assert checkpoints == ["best.ckpt", "last.ckpt"]
        assert metrics["checkpoints"][stage] == str(stable)


def fit_scripted(folder: Path, callback: ModelCheckpoint, epochs: int, ckpt_path=None) -> None:
    last = ModelCheckpoint(dirpath=str(folder), save_top_k=0, save_last=True)
    trainer = pl.Trainer(
        max_epochs=epochs,
        limit_train_batches=1,
        limit_val_batches=1,
        callbacks=[callback, last],
        logger=False,
        enable_progress_bar=False,
        enable_model_summary=False,
    )
    trainer.fit(ScriptedScore(), ckpt_path=ckpt_path)


class OlderBestCheckpoint(ModelCheckpoint):
    """BestCheckpoint as an older mulvprl configured it (Lightning's numbered file)."""

    # Lightning keys a callback's state by its class name: the one older checkpoints hold.
    __qualname__ = "BestCheckpoint"


def test_a_stage_of_an_older_mulvprl_resumes_into_one_best_ckpt(tmp_path: Path) -> None:
    """Older stages kept `best-NNN.ckpt` and best.ckpt as a hard link to it; resumed, the next
    best replaces best.ckpt (the old numbered file keeps its weights until it is removed)."""
    old = OlderBestCheckpoint(
        dirpath=str(tmp_path),
        filename="best-{epoch:03d}",
        auto_insert_metric_name=False,
        monitor="val/x",
        save_top_k=1,
    )
    fit_scripted(tmp_path, old, epochs=3)  # best: epoch 1
    os.link(tmp_path / "best-001.ckpt", tmp_path / "best.ckpt")
    best = BestCheckpoint(dirpath=str(tmp_path), monitor="val/x", save_top_k=1)
    fit_scripted(tmp_path, best, epochs=len(SCORES), ckpt_path=tmp_path / "last.ckpt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["best.ckpt", "last.ckpt"]
    assert torch.load(tmp_path / "best.ckpt", weights_only=True)["epoch"] == 3
    assert Path(best.best_model_path) == tmp_path / "best.ckpt"


def test_best_checkpoint_is_one_file_or_none() -> None:
    with pytest.raises(MulvprlError, match="save_top_k=3: expected 1"):
        BestCheckpoint(dirpath=".", monitor="val/x", save_top_k=3)
