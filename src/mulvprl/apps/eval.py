"""mulvprl-eval: evaluate a trained checkpoint on a split; metrics.json, predictions.csv, pictures.

On a training run's best checkpoint with the run's own data, the metrics equal the run's test
metrics (same loader, same NavigationMetrics, same precision). Output goes to
`<run dir>/eval/<stage>-<checkpoint name>/<split>/` unless `out_dir=` says otherwise.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch
from hydra.utils import instantiate
from lightning.pytorch.loggers import TensorBoardLogger, WandbLogger
from matplotlib.image import imread
from omegaconf import DictConfig, OmegaConf, open_dict

from mulvprl.apps.cli import hydra_app
from mulvprl.apps.loggers import LogJob, build_loggers, finish_loggers
from mulvprl.checkpoints import TrainedSystem, load_trained
from mulvprl.datamodules import data_preprocess
from mulvprl.errors import MulvprlError, exit_on_user_error
from mulvprl.evaluation import (
    MissingExtraError,
    confusion_picture,
    evaluate,
    metrics_record,
    representation_map,
    steering_curves,
    steering_histogram,
    write_predictions_csv,
)
from mulvprl.evaluation.calibration import calibrate, calibration_metrics, write_calibration
from mulvprl.models import count_parameters, trainable_parameters
from mulvprl.run_dir import METRICS_FILE, write_json_atomic
from mulvprl.tasks import TESTING, VALIDATION

PREDICTIONS_FILE = "predictions.csv"
PICTURES = (
    "steering_curves.png",
    "steering_histogram.png",
    "confusion_matrix.png",
    "map_*.png",
)
# Keys that define the sequence windows: a system's, kept when it is evaluated on other data.
SEQUENCE_KEYS = ("history", "step", "future", "start")


def data_config(cfg: DictConfig, run_config: DictConfig) -> DictConfig:
    """The run's own data config, or `data=...` with the run's sequence keys."""
    if cfg.get("data") is None:
        return run_config.data
    data = OmegaConf.create(OmegaConf.to_container(cfg.data, resolve=True))
    with open_dict(data):
        for key in SEQUENCE_KEYS:
            if key in run_config.data:
                data[key] = run_config.data[key]
    return data


def run_eval(cfg: DictConfig) -> dict[str, Any]:
    """Evaluate `cfg.ckpt` on `cfg.split`; write the files into `cfg.out_dir`; return metrics."""
    if OmegaConf.is_missing(cfg, "ckpt"):
        raise MulvprlError("ckpt: missing (usage: mulvprl-eval ckpt=RUN/STAGE/best.ckpt)")
    trained = load_trained(cfg.ckpt)
    run_config = trained.config
    datamodule = instantiate(data_config(cfg, run_config))
    trained_size = data_preprocess(run_config.data).output_size
    if datamodule.image_size != trained_size:
        raise MulvprlError(
            f"data: frames are (H, W)={list(datamodule.image_size)} but {cfg.ckpt} was trained "
            f"on {list(trained_size)} (set data.width / data.height)"
        )
    device = (
        cfg.device if cfg.device != "auto" else ("cuda" if torch.cuda.is_available() else "cpu")
    )
    precision = cfg.precision or run_config.trainer.get("precision") or "32-true"
    epsilons = tuple(float(e) for e in cfg.epsilons)
    evaluation = evaluate(trained.module, datamodule, cfg.split, device, precision, epsilons)

    out_dir = Path(cfg.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    clear_outputs(out_dir)
    run_info = {"system": run_config.system, "data": datamodule.name, "seed": run_config.seed}
    metrics = {
        **run_info,
        "ckpt": str(trained.path),
        "stage": trained.stage,
        "trained_on": run_config.data.name,
        "precision": str(precision),
        "params/total": count_parameters(trained.module, keras_style=True),
        "params/trainable": trainable_parameters(trained.module),
        **metrics_record(evaluation, epsilons),
    }
    if cfg.get("calibrate", False):
        metrics.update(calibrate_checkpoint(trained, datamodule, device, precision))
    write_json_atomic(out_dir / METRICS_FILE, metrics)
    write_predictions_csv(evaluation.predictions, out_dir / PREDICTIONS_FILE)
    pictures = draw_pictures(cfg, evaluation, out_dir, run_info) if cfg.pictures else {}
    if cfg.get("logger"):
        log_results(cfg, metrics, pictures, out_dir, run_info, run_config)
    print(f"mulvprl-eval: {cfg.split} of {run_info['data']} -> {out_dir}")
    return metrics


def calibrate_checkpoint(
    trained: TrainedSystem, datamodule: Any, device: str, precision: str | int
) -> dict[str, Any]:
    """Fit p_coll's temperature on the validation split, write it beside the checkpoint (where a
    flight finds it); metrics.json's calibration/* numbers (the test split's held out)."""
    result = calibrate(trained.module, datamodule, device, precision, VALIDATION, (TESTING,))
    if result is None:
        raise MulvprlError(
            f"calibrate=true: {trained.path} has no collision head (calibrate the coll_ckpt "
            "system whose collision head sets the speed)"
        )
    about = {"system": trained.config.get("system"), "data": datamodule.name}
    path = write_calibration(trained.path, result, **about)
    numbers = calibration_metrics(result)
    print(
        f"mulvprl-eval: p_coll temperature {result['temperature']:.4g} (validation ECE "
        f"{numbers['calibration/validation_ece_before']:.4f} -> "
        f"{numbers['calibration/validation_ece_after']:.4f}) -> {path}"
    )
    return {**numbers, "calibration_file": str(path)}


def clear_outputs(out_dir: Path) -> None:
    """Remove the files an earlier evaluation wrote here, so that none (a map that `maps=[]` no
    longer draws) stays beside the new numbers; other files are left alone."""
    for pattern in (METRICS_FILE, PREDICTIONS_FILE, *PICTURES):
        for path in out_dir.glob(pattern):
            path.unlink()


def draw_pictures(
    cfg: DictConfig, evaluation: Any, out_dir: Path, run_info: dict[str, Any]
) -> dict[str, Path]:
    """Every picture into out_dir; a map whose library is missing is skipped with a warning."""
    title = f"{run_info['system']} on {run_info['data']}: "
    predictions = evaluation.predictions
    pictures = {
        "steering_curves": steering_curves(
            predictions, out_dir / "steering_curves.png", cfg.max_trajectories, title
        ),
        "steering_histogram": steering_histogram(
            predictions, out_dir / "steering_histogram.png", title
        ),
    }
    if evaluation.confusion is not None:
        pictures["confusion_matrix"] = confusion_picture(
            evaluation.confusion, out_dir / "confusion_matrix.png", title
        )
    for method in cfg.maps or []:
        try:
            pictures[f"map_{method}"] = representation_map(
                predictions, out_dir / f"map_{method}.png", method, cfg.max_points, cfg.seed, title
            )
        except MissingExtraError as error:
            print(f"warning: {error}; map skipped", file=sys.stderr)
    return pictures


def log_results(
    cfg: DictConfig,
    metrics: dict[str, Any],
    pictures: dict[str, Path],
    out_dir: Path,
    run_info: dict[str, Any],
    run_config: DictConfig,
) -> None:
    """Numbers as metrics, pictures as images (TensorBoard, W&B); CSV gets the numbers only."""
    numbers = {k: v for k, v in metrics.items() if isinstance(v, float | int) and "/" in k}
    hyperparameters = {
        "eval": {k: str(v) for k, v in cfg.items() if k not in ("logger", "data")},
        "run": OmegaConf.to_container(run_config, resolve=True),
    }
    job = LogJob(out_dir, out_dir, f"eval-{cfg.split}", "eval", run_info, tags=(cfg.split,))
    loggers = build_loggers(cfg.logger, job)
    for logger in loggers:
        logger.log_hyperparams(hyperparameters)
        logger.log_metrics({k: float(v) for k, v in numbers.items()}, step=0)
        for name, path in pictures.items():
            if isinstance(logger, TensorBoardLogger):
                image = np.ascontiguousarray(imread(path)[..., :3])
                logger.experiment.add_image(f"eval/{name}", image, 0, dataformats="HWC")
            elif isinstance(logger, WandbLogger):
                logger.log_image(key=f"eval/{name}", images=[str(path)], step=0)
        logger.finalize("success")
    finish_loggers(loggers)


@hydra_app("eval")
def main(cfg: DictConfig) -> None:
    with exit_on_user_error():
        run_eval(cfg)


if __name__ == "__main__":
    main()
