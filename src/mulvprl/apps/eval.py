"""mulvprl-eval: evaluate a trained checkpoint on a split; metrics.json, predictions.csv, pictures.

On a training run's best checkpoint with the run's own data, the metrics equal the run's test
metrics (same loader, same NavigationMetrics, same precision). Output goes to
`<run dir>/eval/<stage>-<checkpoint name>/<split>/` unless `out_dir=` says otherwise. The
evaluation itself is `mulvprl.evaluation.run`; this app adds the loggers.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np
from hydra.core.hydra_config import HydraConfig
from lightning.pytorch.loggers import TensorBoardLogger, WandbLogger
from matplotlib.image import imread
from omegaconf import DictConfig, OmegaConf

from mulvprl.apps.cli import created_run_folder, discarded_if_failed, hydra_app
from mulvprl.apps.console import route_lightning_logs
from mulvprl.apps.report import print_results
from mulvprl.apps.user_errors import exit_on_user_error
from mulvprl.evaluation.run import EvalOptions, Evaluated, evaluate_checkpoint
from mulvprl.training.loggers import LogJob, build_loggers, finish_loggers

log = logging.getLogger(__name__)


def run_eval(cfg: DictConfig) -> dict[str, Any]:
    """Evaluate `cfg.ckpt` on `cfg.split`; write the files into `cfg.out_dir` (and log them to
    `cfg.logger`); return metrics."""
    options = EvalOptions.from_mapping(cfg)
    evaluated = evaluate_checkpoint(options)
    if cfg.get("logger"):
        log_results(cfg, evaluated, options.out_dir)
    log.info(f"{cfg.split} of {evaluated.run_info['data']} -> {options.out_dir}")
    return evaluated.metrics


def log_results(cfg: DictConfig, evaluated: Evaluated, out_dir: Path) -> None:
    """Numbers as metrics, pictures as images (TensorBoard, W&B); CSV gets the numbers only."""
    metrics, run_info = evaluated.metrics, evaluated.run_info
    numbers = {k: v for k, v in metrics.items() if isinstance(v, float | int) and "/" in k}
    hyperparameters = {
        "eval": {k: str(v) for k, v in cfg.items() if k not in ("logger", "data")},
        "run": OmegaConf.to_container(evaluated.run_config, resolve=True),
    }
    job = LogJob(out_dir, out_dir, f"eval-{cfg.split}", "eval", run_info, tags=(cfg.split,))
    loggers = build_loggers(cfg.logger, job)
    for logger in loggers:
        logger.log_hyperparams(hyperparameters)
        logger.log_metrics({k: float(v) for k, v in numbers.items()}, step=0)
        for name, path in evaluated.pictures.items():
            if isinstance(logger, TensorBoardLogger):
                image = np.ascontiguousarray(imread(path)[..., :3])
                logger.experiment.add_image(f"eval/{name}", image, 0, dataformats="HWC")
            elif isinstance(logger, WandbLogger):
                logger.log_image(key=f"eval/{name}", images=[str(path)], step=0)
        logger.finalize("success")
    finish_loggers(loggers)


@hydra_app("eval")
def main(cfg: DictConfig) -> None:
    route_lightning_logs()
    hydra_cfg = HydraConfig.get()
    out, own = hydra_cfg.runtime.output_dir, [f"{hydra_cfg.job.name}.log"]
    with exit_on_user_error(), discarded_if_failed(out, created_run_folder(out), own):
        metrics = run_eval(cfg)
    print_results(metrics, Path(cfg.out_dir))


if __name__ == "__main__":
    main()
