"""Evaluating one checkpoint on a split into a folder: metrics.json, predictions.csv, pictures, and
on request p_coll's calibration beside the checkpoint (what mulvprl-eval and mulvprl-paper run).

On a training run's best checkpoint with the run's own data, the metrics equal the run's test
metrics (same loader, same NavigationMetrics, same precision).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf, open_dict

from mulvprl.checkpoints import TrainedSystem, load_trained
from mulvprl.datamodules import data_preprocess
from mulvprl.errors import MulvprlError
from mulvprl.evaluation import (
    MissingExtraError,
    confusion_picture,
    evaluate,
    metrics_record,
    representation_map,
    steering_curves,
    steering_histogram,
    write_free_views_csv,
    write_predictions_csv,
)
from mulvprl.evaluation.calibration import (
    calibrate,
    calibration_metrics,
    refusal,
    write_calibration,
)
from mulvprl.models import count_parameters, trainable_parameters
from mulvprl.run_dir import METRICS_FILE, write_json_atomic
from mulvprl.tasks import TESTING, VALIDATION

log = logging.getLogger(__name__)
PREDICTIONS_FILE = "predictions.csv"
FREE_VIEWS_FILE = "free_views.csv"
PICTURES = (
    "steering_curves.png",
    "steering_histogram.png",
    "confusion_matrix.png",
    "map_*.png",
)
# Keys that define the sequence windows: a system's, kept when it is evaluated on other data.
SEQUENCE_KEYS = ("history", "step", "future", "start")


@dataclass(frozen=True)
class EvalOptions:
    """What to evaluate and how: `ckpt` on `split` into `out_dir`, on `data` (a data config,
    None: the run's own), on `device` (auto: cuda when available) at `precision` (None: the
    run's); acc_ε at `epsilons`; the pictures with `maps` of at most `max_points` samples and
    `max_trajectories` panels, seeded by `seed`; `calibrate` also fits p_coll's temperature,
    written unless it makes the validation ECE worse (`calibrate_force`: written anyway)."""

    ckpt: str
    split: str
    out_dir: Path
    data: DictConfig | None
    device: str
    precision: str | int | None
    epsilons: tuple[float, ...]
    pictures: bool
    calibrate: bool
    calibrate_force: bool
    maps: tuple[str, ...]
    max_points: int
    max_trajectories: int
    seed: int

    @classmethod
    def from_mapping(cls, cfg: Mapping[str, Any]) -> EvalOptions:
        """From mulvprl-eval's config keys (conf/eval.yaml)."""
        if OmegaConf.is_missing(cfg, "ckpt"):
            raise MulvprlError("ckpt: missing (usage: mulvprl-eval ckpt=RUN/STAGE/best.ckpt)")
        return cls(
            ckpt=cfg["ckpt"],
            split=cfg["split"],
            out_dir=Path(cfg["out_dir"]),
            data=cfg.get("data"),
            device=cfg["device"],
            precision=cfg["precision"],
            epsilons=tuple(float(e) for e in cfg["epsilons"]),
            pictures=cfg["pictures"],
            calibrate=cfg.get("calibrate", False),
            calibrate_force=cfg.get("calibrate_force", False),
            maps=tuple(cfg["maps"] or ()),
            max_points=cfg["max_points"],
            max_trajectories=cfg["max_trajectories"],
            seed=cfg["seed"],
        )


@dataclass(frozen=True)
class Evaluated:
    """An evaluation's metrics (as in metrics.json), its pictures, and the run it evaluated."""

    metrics: dict[str, Any]
    pictures: dict[str, Path]
    run_info: dict[str, Any]  # system, data (the evaluated data's name), seed
    run_config: DictConfig


def data_config(data: DictConfig | None, run_config: DictConfig) -> DictConfig:
    """The run's own data config, or `data` with the run's sequence keys."""
    if data is None:
        return run_config.data
    data = OmegaConf.create(OmegaConf.to_container(data, resolve=True))
    with open_dict(data):
        for key in SEQUENCE_KEYS:
            if key in run_config.data:
                data[key] = run_config.data[key]
    return data


def evaluate_checkpoint(options: EvalOptions) -> Evaluated:
    """Evaluate `options.ckpt` on `options.split`; write the files into `options.out_dir`."""
    trained = load_trained(options.ckpt)
    run_config = trained.config
    datamodule = instantiate(data_config(options.data, run_config))
    trained_size = data_preprocess(run_config.data).output_size
    if datamodule.image_size != trained_size:
        raise MulvprlError(
            f"data: frames are (H, W)={list(datamodule.image_size)} but {options.ckpt} was "
            f"trained on {list(trained_size)} (set data.width / data.height)"
        )
    device = options.device
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    precision = options.precision or run_config.trainer.get("precision") or "32-true"
    epsilons = options.epsilons
    log.info(f"evaluating {options.ckpt} on the {options.split} split of {datamodule.name}")
    evaluation = evaluate(trained.module, datamodule, options.split, device, precision, epsilons)

    out_dir = options.out_dir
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
    if options.calibrate:
        force = options.calibrate_force
        metrics.update(calibrate_checkpoint(trained, datamodule, device, precision, force))
    write_json_atomic(out_dir / METRICS_FILE, metrics)
    write_predictions_csv(evaluation.predictions, out_dir / PREDICTIONS_FILE)
    write_free_views_csv(
        evaluation.predictions, evaluation.distance_ahead, out_dir / FREE_VIEWS_FILE
    )
    pictures = draw_pictures(options, evaluation, run_info) if options.pictures else {}
    return Evaluated(metrics, pictures, run_info, run_config)


def calibrate_checkpoint(
    trained: TrainedSystem, datamodule: Any, device: str, precision: str | int, force: bool = False
) -> dict[str, Any]:
    """Fit p_coll's temperature on the validation split, write it beside the checkpoint (where
    `mulvprl-fly calibration=auto` finds it) unless it makes the validation ECE worse and not
    `force`; metrics.json's calibration/* numbers (the test split's held out)."""
    result = calibrate(trained.module, datamodule, device, precision, VALIDATION, (TESTING,))
    if result is None:
        raise MulvprlError(
            f"calibrate=true: {trained.path} has no collision head (calibrate the coll_ckpt "
            "system whose collision head sets the speed)"
        )
    numbers = calibration_metrics(result)
    refused = None if force else refusal(result, "calibrate_force")
    if refused is not None:
        log.warning(refused)
        return {**numbers, "calibration_file": None}
    about = {"system": trained.config.get("system"), "data": datamodule.name}
    path = write_calibration(trained.path, result, **about)
    log.info(
        f"p_coll temperature {result['temperature']:.4g} (validation ECE "
        f"{numbers['calibration/validation_ece_before']:.4f} -> "
        f"{numbers['calibration/validation_ece_after']:.4f}) -> {path}"
    )
    return {**numbers, "calibration_file": str(path)}


def clear_outputs(out_dir: Path) -> None:
    """Remove the files an earlier evaluation wrote here, so that none (a map that `maps=[]` no
    longer draws) stays beside the new numbers; other files are left alone."""
    for pattern in (METRICS_FILE, PREDICTIONS_FILE, FREE_VIEWS_FILE, *PICTURES):
        for path in out_dir.glob(pattern):
            path.unlink()


def draw_pictures(
    options: EvalOptions, evaluation: Any, run_info: dict[str, Any]
) -> dict[str, Path]:
    """Every picture into out_dir; a map whose library is missing is skipped with a warning."""
    out_dir = options.out_dir
    title = f"{run_info['system']} on {run_info['data']}: "
    predictions = evaluation.predictions
    pictures = {
        "steering_curves": steering_curves(
            predictions, out_dir / "steering_curves.png", options.max_trajectories, title
        ),
        "steering_histogram": steering_histogram(
            predictions, out_dir / "steering_histogram.png", title
        ),
    }
    if evaluation.confusion is not None:
        pictures["confusion_matrix"] = confusion_picture(
            evaluation.confusion, out_dir / "confusion_matrix.png", title
        )
    for method in options.maps:
        log.info(
            f"drawing the {method} map of at most {options.max_points} representations "
            "(a minute or two on a CPU; maps=[] skips it)"
        )
        try:
            pictures[f"map_{method}"] = representation_map(
                predictions,
                out_dir / f"map_{method}.png",
                method,
                options.max_points,
                options.seed,
                title,
            )
        except MissingExtraError as error:
            log.warning(f"{error}; map skipped")
    return pictures
