"""One training run as `mulvprl-train` runs it, callable from Python with a composed run config
(`mulvprl.conf.compose("train", [...])`): its stages, or its DAgger rounds, under the run
directory's lock, and the validation value a sweeper optimises."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from lightning.pytorch.utilities import rank_zero_only
from omegaconf import DictConfig

from mulvprl.errors import MulvprlError
from mulvprl.run_dir import LOCK_FILE, STAGE_DONE_FILE, discard_failed_start, read_json, run_lock
from mulvprl.training.console import PhaseTimer
from mulvprl.training.dagger import DaggerOptions, final_stage_dir, round_dir, train_dagger
from mulvprl.training.run_checks import check_run_config
from mulvprl.training.stages import train_stages

log = logging.getLogger(__name__)


def dagger_options(cfg: DictConfig) -> DaggerOptions:
    return DaggerOptions(**(cfg.get("dagger") or {}))


def train_run(
    cfg: DictConfig, run_dir: Path, timer: PhaseTimer | None = None, log_file: str | None = None
) -> dict[str, Any]:
    """Train the run of `cfg` in `run_dir` holding its lock and return its metrics; a start that
    fails before its first checkpoint leaves no run folder behind (`log_file`: the app's log
    there, removed with it). DDP's other ranks join the rank-0 process that holds the lock."""
    timer = timer or PhaseTimer()
    options = dagger_options(cfg)

    def run() -> dict[str, Any]:
        check_run_config(cfg)
        if options.rounds:
            return train_dagger(cfg, run_dir, options, timer)
        return train_stages(cfg, run_dir, timer)

    if rank_zero_only.rank != 0:
        return run()
    with run_lock(run_dir):
        try:
            return run()
        except Exception:
            own = [".hydra", *([log_file] if log_file else []), *cfg.stages, "wandb", LOCK_FILE]
            if options.rounds:
                own += [round_dir(run_dir, r).name for r in range(options.rounds + 1)]
            if discard_failed_start(run_dir, Path(cfg.paths.output_dir), own):
                log.info(f"Removed {run_dir}: the run failed before its first checkpoint")
            raise


def optimized_value(cfg: DictConfig, run_dir: Path) -> float | None:
    """The final stage's last validation value of `cfg.optimized_metric` (None when unset), as
    its done.json stores it: the same for a run just trained, resumed or finished long ago."""
    name = cfg.get("optimized_metric")
    if name is None:
        return None
    done_path = final_stage_dir(run_dir, dagger_options(cfg), list(cfg.stages)[-1])
    done_path = done_path / STAGE_DONE_FILE
    stored = (read_json(done_path) or {}).get("validation")
    if stored is None:
        raise MulvprlError(
            f"{done_path}: no validation metrics stored (a run of an older mulvprl, or one not "
            "finished); resume=false trains it again"
        )
    if name not in stored:
        raise MulvprlError(
            f"optimized_metric={name}: not a validation metric of the final stage "
            f"(expected one of {', '.join(sorted(stored)) or 'none: it was never validated'})"
        )
    return float(stored[name])
