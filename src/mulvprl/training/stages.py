"""Fit a system's stages in order on one dataset, resumably, then test the final one.

A stage is a node of the run config (`stages.<name>`: its module, monitor, trainer keys and the
stage it starts from); each lives in `<run dir>/<stage>/` with its checkpoints, its logs and a
`done.json` once fitted. Rerunning continues the unfinished stage from its `last.ckpt`.
"""

from __future__ import annotations

import copy
import logging
import math
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
from hydra.utils import instantiate
from lightning.pytorch.utilities import rank_zero_only
from omegaconf import DictConfig, OmegaConf, open_dict

from mulvprl.allocator import keep_freed_memory
from mulvprl.control.flight_settings import carried_controller, carried_settings
from mulvprl.lightning_modules import (
    AtomicCheckpointIO,
    BestCheckpoint,
    ResumeState,
    RunConfig,
    ValidationRecord,
)
from mulvprl.lightning_modules.flight_validation import PROGRESS
from mulvprl.memory import MemoryOptions, fit_in_memory
from mulvprl.models import count_parameters, trainable_parameters
from mulvprl.run_dir import (
    METRICS_FILE,
    STAGE_DONE_FILE,
    checkpoint_config,
    checkpoint_step,
    read_json,
    replacing_run,
    resumable_checkpoint,
    write_json_atomic,
)
from mulvprl.tasks import TESTING
from mulvprl.training.calibration import calibrate_final
from mulvprl.training.console import PhaseTimer, StageSummary, log_validation
from mulvprl.training.loggers import (
    CSV_HISTORY,
    LogJob,
    build_loggers,
    finish_loggers,
    has_logged,
    replay_history,
    run_tags,
)
from mulvprl.training.sim_data import FlightValidationOptions, flight_validation

log = logging.getLogger(__name__)
# Expected here, so not worth a user's attention: stage II keeps its frozen backbone in eval mode
# on purpose, the best and the last checkpoint share the stage folder, and a run resumed from a
# mid-epoch last.ckpt is exact although its DataLoader has no state_dict: the DataModule's batch
# sampler orders batches by (seed, epoch) and skips those already consumed
# (tests/app/test_train.py: test_resume_after_crash_matches_uninterrupted_run).
warnings.filterwarnings("ignore", message=r"Found \d+ module\(s\) in eval mode")
warnings.filterwarnings("ignore", message=r"Checkpoint directory .* exists and is not empty")
warnings.filterwarnings("ignore", message=r"You're resuming from a checkpoint that ended before")


def finished_metrics(run_dir: Path, resume: bool) -> dict[str, Any] | None:
    """A finished run's metrics, or None to train (always with `resume` false: the caller trains
    it again inside `replacing_run`, which keeps the old run until the new one has finished)."""
    metrics_path = run_dir / METRICS_FILE
    if not resume:
        return None
    if metrics_path.is_file():
        log.info(f"Run already finished; results in {metrics_path} (resume=false to train again)")
        return read_json(metrics_path) or {}
    return None


def log_to_new_loggers(cfg: DictConfig, run_dir: Path, label: str = "") -> None:
    """Send a finished run to the configured loggers that have not logged it (`logger=wandb`
    after a CSV run): each stage's CSV history, with the hyperparameters it was trained with."""
    logger_cfg = cfg.get("logger") or {}
    run_info = {"system": cfg.system, "data": cfg.data.name, "seed": cfg.seed}
    for name in cfg.stages:
        stage_dir = run_dir / name
        new = [key for key in logger_cfg if not has_logged(key, stage_dir)]
        last, history = stage_dir / "last.ckpt", stage_dir / CSV_HISTORY
        if not new or not last.is_file():  # not trained here (a DAgger round's copied stage)
            continue
        if not history.is_file():
            log.warning(
                f"{stage_dir}: not logged to {', '.join(new)} and no {CSV_HISTORY} to send "
                "them; resume=false trains the run again with these loggers"
            )
            continue
        config = checkpoint_config(last) or OmegaConf.to_container(cfg, resolve=True)
        job = LogJob(stage_dir, run_dir, label + name, name, run_info, tags=run_tags(config))
        rows = replay_history(OmegaConf.masked_copy(logger_cfg, new), job, config, history)
        sent = ", ".join(new)
        log.info(f"Stage {label}{name}: its {rows} logged rows ({history}) sent to {sent}")


def stage_trainer_config(cfg: DictConfig, stage_cfg: DictConfig) -> DictConfig:
    """`trainer.<key>` applies to every stage; a stage's own value fills the keys left null."""
    merged = copy.deepcopy(cfg.trainer)
    with open_dict(merged):
        for key, value in (stage_cfg.get("trainer") or {}).items():
            if merged.get(key) is None:
                merged[key] = value
    return merged


def build_callbacks(
    cfg: DictConfig,
    stage: str,
    stage_dir: Path,
    monitor: str,
    mode: str,
    config: dict[str, Any],
    record: ValidationRecord,
    summary: bool = False,
    extra: Sequence[pl.Callback] = (),
) -> list[pl.Callback]:
    """The configured callbacks of one stage, completed with its folder and monitor."""
    callbacks: list[pl.Callback] = [StageSummary(stage)] if summary else []
    callbacks += extra
    for name, callback_cfg in (cfg.callbacks or {}).items():
        callback = instantiate(callback_cfg)
        if name == "best_checkpoint":
            callback = callback(dirpath=str(stage_dir), monitor=monitor, mode=mode)
        elif name == "last_checkpoint":
            callback = callback(dirpath=str(stage_dir))
        elif name == "progress_bar" and not isinstance(callback, pl.Callback):
            callback = callback(stage=stage)
        callbacks.append(callback)
    # The checkpoint Lightning tests with ckpt_path="best" is the first ModelCheckpoint.
    callbacks.sort(
        key=lambda c: not isinstance(c, pl.callbacks.ModelCheckpoint) or c.monitor is None
    )
    return [*callbacks, ResumeState(), RunConfig(config, stage), record]


def stable_best(best_model_path: str, stage_dir: Path) -> str:
    """`<stage>/best.ckpt` (BestCheckpoint's one file; in a stage of an older mulvprl, a hard link
    to its `best-NNN.ckpt`); `last.ckpt` for a stage without a best checkpoint."""
    stable = stage_dir / BestCheckpoint.STABLE_NAME
    if best_model_path and stable.is_file():
        return str(stable)
    return best_model_path or str(stage_dir / "last.ckpt")


def scored_frames(trainer: pl.Trainer, datamodule: Any) -> dict[str, int | str]:
    """Which test frames the metrics are over, so a comparison can tell whether two runs' numbers
    compare: all of them, or the first batches of every process under `limit_test_batches`
    (DistributedSampler deals sample i to process i mod world size)."""
    batches = trainer.num_test_batches[0]
    tested = batches * datamodule.eval_batch_size * trainer.world_size
    return datamodule.scored_frames(TESTING, int(tested) if math.isfinite(tested) else None)


def train_stages(
    cfg: DictConfig, run_dir: Path, timer: PhaseTimer | None = None, label: str = ""
) -> dict[str, Any]:
    """Fit every stage of `cfg.stages` in order, test the last one, write metrics.json. `label`
    prefixes the stage names in timings and logger runs (a DAgger round's `round1/`)."""
    timer = timer or PhaseTimer()
    run_dir.mkdir(parents=True, exist_ok=True)
    finished = finished_metrics(run_dir, cfg.resume)
    if finished is not None:
        if rank_zero_only.rank == 0:
            log_to_new_loggers(cfg, run_dir, label)
        return finished
    if rank_zero_only.rank != 0:  # DDP: the first process keeps the run directory
        return fit_and_test(cfg, run_dir, timer, label)
    with replacing_run(run_dir, [*cfg.stages, METRICS_FILE], enabled=not cfg.resume):
        return fit_and_test(cfg, run_dir, timer, label)


def fit_and_test(cfg: DictConfig, run_dir: Path, timer: PhaseTimer, label: str) -> dict[str, Any]:
    """`train_stages` once the run is to be trained: each stage fitted or resumed, the final
    one tested (and calibrated with `calibrate_coll`), metrics.json written."""
    # Under DDP every process runs this function; only the first one writes run files.
    is_main = rank_zero_only.rank == 0
    if cfg.get("keep_freed_memory", False):
        keep_freed_memory()
    run_info = {"system": cfg.system, "data": cfg.data.name, "seed": cfg.seed}
    config = OmegaConf.to_container(cfg, resolve=True)
    datamodule = instantiate(cfg.data)
    memory = MemoryOptions(**cfg.memory)
    validation = FlightValidationOptions(**(cfg.get("flight_validation") or {}))
    # what its checkpoints will fly with; closed-loop validation flies them so too
    controller = carried_controller(carried_settings(cfg.get("flight"), "flight"))
    best: dict[str, str] = {}
    final = list(cfg.stages)[-1]
    module = trainer = None
    for name, stage_cfg in cfg.stages.items():
        stage_dir = run_dir / name
        done = read_json(stage_dir / STAGE_DONE_FILE)
        if done is not None:
            best[name] = done["best_checkpoint"]
            log.info(f"Stage {name} already finished; best checkpoint {best[name]}")
            if name != final:
                continue
        pl.seed_everything(cfg.seed, workers=True)
        extra = (
            {"backbone_checkpoint": best[stage_cfg.init_from]} if stage_cfg.get("init_from") else {}
        )
        module = instantiate(stage_cfg.module, **extra)
        # A resumed stage continues its logs from its checkpoint's step.
        if done is None:
            resume_from = resumable_checkpoint(stage_dir)
            resume_step = checkpoint_step(resume_from) if resume_from else None
        else:  # the final stage, tested again: its training rows stay, its test rows go
            resume_from, last = None, stage_dir / "last.ckpt"
            resume_step = checkpoint_step(last) if last.is_file() else None
        job = LogJob(stage_dir, run_dir, label + name, name, run_info, tags=run_tags(config))
        loggers = build_loggers(cfg.get("logger"), job, resume_step)
        for logger in loggers:
            logger.log_hyperparams(config)
        trainer_cfg = stage_trainer_config(cfg, stage_cfg)
        record = ValidationRecord()
        monitor, mode = stage_cfg.monitor, stage_cfg.get("mode", "min")
        flights = (
            flight_validation(validation, cfg.data, int(cfg.seed), controller)
            if name == final
            else None
        )
        if flights is not None and validation.monitor:
            monitor, mode = PROGRESS, "max"
        trainer = instantiate(
            trainer_cfg,
            default_root_dir=str(stage_dir),
            callbacks=build_callbacks(
                cfg,
                name,
                stage_dir,
                monitor,
                mode,
                config,
                record,
                summary=bool(trainer_cfg.get("enable_model_summary", True)),
                extra=[flights] if flights is not None else [],
            ),
            logger=loggers or False,
            plugins=[AtomicCheckpointIO()],
        )
        if done is None:
            what = f"experiment={run_info['system']} data={cfg.data.name} stage {name}"
            keep = bool(cfg.get("keep_freed_memory", False))
            fit_in_memory(module, trainer, datamodule, cfg.data, memory, what, keep)
            with timer(label + name, "fit"):
                trainer.fit(module, datamodule=datamodule, ckpt_path=resume_from)
            precompute = getattr(module, "precompute_seconds", None)
            if precompute is not None:
                timer.phases.append((label + name, "  of which features", precompute))
            best[name] = stable_best(trainer.checkpoint_callback.best_model_path, stage_dir)
            log_validation(label + name, record.metrics)
            if is_main:
                done = {"best_checkpoint": best[name], "validation": record.metrics}
                write_json_atomic(stage_dir / STAGE_DONE_FILE, done)
        if name != final:
            finish_loggers(trainer.loggers)

    with timer(label + final, "test"):
        # verbose=False: the app prints the results once, in its own table (mulvprl.apps.report).
        (results,) = trainer.test(
            module, datamodule=datamodule, ckpt_path=best[final], verbose=False
        )
    finish_loggers(trainer.loggers)
    metrics = {
        **run_info,
        "params/total": count_parameters(module, keras_style=True),
        "params/trainable": trainable_parameters(module),
        "checkpoints": best,
        **{k: float(v) for k, v in sorted(results.items())},
        **{f"test/{k}": v for k, v in scored_frames(trainer, datamodule).items()},
    }
    if is_main and cfg.get("calibrate_coll", False):
        with timer(label + final, "calibrate"):
            precision = cfg.trainer.get("precision") or "32-true"
            device = trainer.strategy.root_device
            force = bool(cfg.get("calibrate_force", False))
            calibrated = calibrate_final(
                best[final], datamodule, device, precision, cfg.system, cfg.data.name, force
            )
            metrics.update(calibrated)
    if is_main:
        write_json_atomic(run_dir / METRICS_FILE, metrics)
    return metrics
