"""The one logger builder of training and evaluation, and how a resumed stage continues its logs."""

from __future__ import annotations

import csv
from pathlib import Path

from omegaconf import OmegaConf

from mulvprl.training.loggers import LogJob, build_loggers

CONFIGS = {
    "csv": {"_target_": "mulvprl.training.loggers.HistoryCSVLogger", "_partial_": True},
    "tensorboard": {
        "_target_": "lightning.pytorch.loggers.TensorBoardLogger",
        "_partial_": True,
        "default_hp_metric": False,
    },
}
RUN_INFO = {"system": "mulvprl", "data": "sim", "seed": 0}


def log_steps(tmp_path: Path, steps: range, value: float, resume_step: int | None) -> None:
    job = LogJob(tmp_path, tmp_path, "head", "head", RUN_INFO)
    for logger in build_loggers(OmegaConf.create(CONFIGS), job, resume_step):
        for step in steps:
            logger.log_metrics({"train/loss": value + step}, step=step)
        logger.log_metrics({"test/loss": -1.0}, step=steps.stop)  # the interrupted test
        logger.finalize("success")


def test_a_resumed_stage_continues_its_csv_and_tensorboard_history(tmp_path: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    log_steps(tmp_path, range(10), 0.0, None)  # killed after step 9; checkpoint at step 6
    log_steps(tmp_path, range(6, 10), 100.0, resume_step=6)
    with open(tmp_path / "csv" / "metrics.csv", newline="") as f:
        rows = [row for row in csv.DictReader(f) if row["train/loss"]]
    assert [int(row["step"]) for row in rows] == list(range(10))
    assert [float(row["train/loss"]) for row in rows] == [*range(6), *range(106, 110)]
    events = EventAccumulator(str(tmp_path / "tensorboard")).Reload()
    scalars = events.Scalars("train/loss")
    assert [s.step for s in scalars] == list(range(10))
    assert [s.value for s in scalars] == [*range(6), *range(106, 110)]


def test_a_fresh_start_replaces_the_csv(tmp_path: Path) -> None:
    log_steps(tmp_path, range(5), 0.0, None)
    log_steps(tmp_path, range(3), 50.0, None)
    with open(tmp_path / "csv" / "metrics.csv", newline="") as f:
        rows = [row for row in csv.DictReader(f) if row["train/loss"]]
    assert [float(row["train/loss"]) for row in rows] == [50.0, 51.0, 52.0]
