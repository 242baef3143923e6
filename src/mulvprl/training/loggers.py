"""The loggers of one stage or one evaluation (CSV, TensorBoard, W&B), one builder for every app.

A resumed stage continues its loggers' history: the CSV keeps its rows, TensorBoard hides the
events after the checkpoint (`purge_step`), W&B continues the same run id. Rows logged after the
checkpoint the stage resumes from are dropped, since the resumed run logs those steps again. A
logger added to a finished stage gets its CSV history replayed (`replay_history`).
"""

from __future__ import annotations

import csv
import netrc
import os
import shutil
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydra.utils import instantiate
from lightning.pytorch.loggers import CSVLogger, Logger, TensorBoardLogger, WandbLogger
from lightning.pytorch.loggers.csv_logs import ExperimentWriter
from lightning.pytorch.loggers.logger import rank_zero_experiment
from omegaconf import DictConfig

WANDB_ID_FILE = "wandb_id"
# What a logger that joins a finished run replays: the stage's CSV history (HistoryCSVLogger's)
CSV_HISTORY = Path("csv") / "metrics.csv"


def wandb_credentials_found() -> bool:
    if os.environ.get("WANDB_API_KEY"):
        return True
    try:
        return netrc.netrc().authenticators("api.wandb.ai") is not None
    except (FileNotFoundError, netrc.NetrcParseError):
        return False


@dataclass(frozen=True)
class LogJob:
    """What the loggers of one job write where: a training stage or an evaluation.

    `log_dir` holds the CSV and TensorBoard folders and the W&B run id; W&B runs are named
    `<system>/<data>/<name>`, grouped by system, one job type per stage (or "eval").
    """

    log_dir: Path
    wandb_dir: Path
    name: str
    job_type: str
    run_info: dict[str, Any]  # system, data, seed
    tags: Sequence[str] = ()


class HistoryCSVLogger(CSVLogger):
    """A CSVLogger that continues `metrics.csv` from `resume_step` instead of deleting it:
    rows with step >= resume_step (logged after the checkpoint) and test rows are dropped."""

    def __init__(self, *args: Any, resume_step: int | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._resume_step = resume_step

    @property
    @rank_zero_experiment
    def experiment(self) -> ExperimentWriter:
        if self._experiment is None:
            self._experiment = HistoryWriter(self.log_dir, self._resume_step)
        return self._experiment


class HistoryWriter(ExperimentWriter):
    def __init__(self, log_dir: str, resume_step: int | None) -> None:
        self.resume_step = resume_step
        super().__init__(log_dir)

    def _check_log_dir_exists(self) -> None:
        path = Path(self.metrics_file_path)
        if self.resume_step is None or not path.is_file():
            super()._check_log_dir_exists()
            return
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            header = list(reader.fieldnames or [])
            rows = [row for row in reader if keep_row(row, self.resume_step)]
        tmp = path.with_name(f".{path.name}.tmp")
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=header)
            writer.writeheader()
            writer.writerows(rows)
        os.replace(tmp, path)
        self.metrics_keys = header


def keep_row(row: dict[str, str], resume_step: int) -> bool:
    """Rows from before the checkpoint; test rows belong to a test that is run again."""
    try:
        step = int(float(row.get("step") or 0))
    except ValueError:
        return False
    tested = any(key.startswith("test/") and value != "" for key, value in row.items())
    return step < resume_step and not tested


def build_loggers(
    logger_cfg: DictConfig | None, job: LogJob, resume_step: int | None = None
) -> list[Logger]:
    """Instantiate the configured loggers of `job`; `resume_step` (the checkpoint's global step)
    continues the history of a resumed stage."""
    loggers: list[Logger] = []
    for name, entry in (logger_cfg or {}).items():
        factory = instantiate(entry)
        if name == "wandb":
            loggers.append(wandb_logger(factory, entry, job))
            continue
        kind = getattr(factory, "func", None)
        extra: dict[str, Any] = {}
        if resume_step is not None and isinstance(kind, type):
            if issubclass(kind, HistoryCSVLogger):
                extra["resume_step"] = resume_step
            elif issubclass(kind, TensorBoardLogger):
                extra["purge_step"] = resume_step
        loggers.append(factory(save_dir=str(job.log_dir), name=name, version="", **extra))
    return loggers


def wandb_logger(factory: Any, entry: DictConfig, job: LogJob) -> Logger:
    # The id is kept beside the job's other logs so that a rerun continues the same W&B run.
    id_file = job.log_dir / WANDB_ID_FILE
    id_file.parent.mkdir(parents=True, exist_ok=True)
    if not id_file.is_file():
        id_file.write_text(uuid.uuid4().hex[:8])
    offline = entry.get("offline")
    if offline is None:
        offline = not wandb_credentials_found()
    info = job.run_info
    return factory(
        save_dir=str(job.wandb_dir),
        name=f"{info['system']}/{info['data']}/{job.name}",
        id=id_file.read_text().strip(),
        resume="allow",
        offline=offline,
        group=info["system"],
        job_type=job.job_type,
        tags=[str(info["data"]), f"seed={info['seed']}", *job.tags],
    )


def run_tags(config: Mapping[str, Any]) -> tuple[str, ...]:
    """W&B tags of a training run beyond dataset and seed: the paper protocol's name and
    mirrored training data, where set, so that a W&B table filtered on them gives
    docs/RESULTS.md's tables (mulvprl-paper)."""
    tags = [f"protocol={config['protocol']}"] if config.get("protocol") else []
    if (config.get("data") or {}).get("mirror_train"):
        tags.append("mirrored")
    return tuple(tags)


def finish_loggers(loggers: Sequence[Logger]) -> None:
    """End the W&B run: wandb keeps one run per process; the next stage needs its own."""
    for logger in loggers:
        if isinstance(logger, WandbLogger) and logger._experiment is not None:
            logger.experiment.finish()


def has_logged(name: str, log_dir: Path) -> bool:
    """Whether the configured logger `name` has logged the job of `log_dir`: its W&B run id or
    its own non-empty folder there (`<log_dir>/<name>/`, as `build_loggers` names it)."""
    if name == "wandb":
        return (log_dir / WANDB_ID_FILE).is_file()
    folder = log_dir / name
    return folder.is_dir() and any(folder.iterdir())


def history_rows(path: Path) -> list[tuple[int, dict[str, float]]]:
    """A CSV history's rows as (step, metrics), in the order they were logged."""
    rows = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            step = int(float(row.pop("step")))
            rows.append((step, {k: float(v) for k, v in row.items() if v not in ("", None)}))
    return rows


def replay_history(
    logger_cfg: DictConfig, job: LogJob, hyperparameters: Mapping[str, Any], history: Path
) -> int:
    """Log a finished job into the loggers of `logger_cfg` as its training did: the
    hyperparameters, then each row of its CSV `history` at its step. What they wrote is removed
    if it fails, so that a rerun tries again. Returns the number of rows."""
    rows = history_rows(history)
    try:
        loggers = build_loggers(logger_cfg, job)
        for logger in loggers:
            logger.log_hyperparams(dict(hyperparameters))
            for step, metrics in rows:
                logger.log_metrics(metrics, step=step)
            logger.finalize("success")
        finish_loggers(loggers)
    except BaseException:
        for name in logger_cfg:
            path = job.log_dir / (WANDB_ID_FILE if name == "wandb" else name)
            if path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
        raise
    return len(rows)
