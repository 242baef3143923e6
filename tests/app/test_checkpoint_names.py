"""`<stage>/best.ckpt`: one name for the best checkpoint, in sync with Lightning's numbered one."""

from __future__ import annotations

import os
from pathlib import Path

import lightning.pytorch as pl
import torch
from lightning.pytorch.demos.boring_classes import BoringModel

from mulvprl import training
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
        filename="best-{epoch:03d}",
        auto_insert_metric_name=False,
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
    assert sorted(p.name for p in tmp_path.iterdir()) == ["best-003.ckpt", "best.ckpt"]
    assert os.path.samefile(tmp_path / "best.ckpt", tmp_path / "best-003.ckpt")


def test_without_a_monitor_best_ckpt_is_the_last_epoch(tmp_path: Path) -> None:
    """`stages.<stage>.monitor=null`: the stage keeps its last epoch, whatever val/x says."""
    seen = StableBestSeen(tmp_path)
    best = BestCheckpoint(
        dirpath=str(tmp_path),
        filename="best-{epoch:03d}",
        auto_insert_metric_name=False,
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
    assert sorted(p.name for p in tmp_path.iterdir()) == ["best-004.ckpt", "best.ckpt"]
    assert os.path.samefile(tmp_path / "best.ckpt", tmp_path / "best-004.ckpt")


def test_run_names_each_stages_best_as_best_ckpt(compose_train, tmp_path: Path) -> None:
    cfg = compose_train("debug=smoke", "report=false")
    run_dir = tmp_path / "run"
    metrics = training.train_stages(cfg, run_dir)
    for stage in ("contrastive", "head"):
        (numbered,) = (run_dir / stage).glob("best-*.ckpt")
        stable = run_dir / stage / "best.ckpt"
        assert os.path.samefile(stable, numbered)
        assert metrics["checkpoints"][stage] == str(stable)
