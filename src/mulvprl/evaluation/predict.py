"""One pass of a trained system over a split: per-sample predictions, representations, metrics.

The pass mirrors Lightning's test loop (the same batches and batch transfer, Lightning's precision
plugin for the run's trainer precision, the same `NavigationMetrics` updated batch by batch), so
the numbers equal those of `trainer.test`.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np
import torch
from lightning.fabric.utilities.exceptions import MisconfigurationException
from lightning.pytorch import LightningModule, Trainer
from lightning.pytorch.plugins.precision import Precision

from mulvprl.datamodules import NavigationDataModule, read_split
from mulvprl.errors import MulvprlError
from mulvprl.metrics import COLLISION_THRESHOLD, NavigationMetrics
from mulvprl.tasks import COLL, COLL_KEY, STEER, STEER_KEY, TESTING, VALIDATION

EVAL_SPLITS = (TESTING, VALIDATION)
DEFAULT_EPSILONS = (0.05, 0.1, 0.2)


@dataclass
class SplitPredictions:
    """Every sample of one split, in loader order; head outputs are NaN where a head is absent."""

    split: str
    trajectories: list[str]
    experiment: np.ndarray
    index: np.ndarray
    task: np.ndarray
    label: np.ndarray
    mirrored: np.ndarray
    steer: np.ndarray
    coll_prob: np.ndarray
    # {task: (N, D)} L2-normalised projections, when the backbone gives them (MulVPRL-like).
    projections: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.label)

    @property
    def prediction(self) -> np.ndarray:
        """The output of each sample's own task: steering value, or collision probability."""
        return np.where(self.task == STEER, self.steer, self.coll_prob)


@dataclass
class Evaluation:
    predictions: SplitPredictions
    metrics: dict[str, float]
    confusion: np.ndarray | None  # [[tn, fp], [fn, tp]] at p >= 0.5, None without a coll head
    references: dict[str, float]
    # Per experiment, the distance ahead (m) of each frame (datamodule.distance_ahead); None
    # where the data cannot say (HDIN, DroNet).
    distance_ahead: list[np.ndarray] | None = None


def precision_plugin(precision: str | int, device: torch.device) -> Precision:
    """Lightning's precision plugin for a trainer precision on `device`, built by a Trainer (so
    "16-mixed" on a CPU becomes bf16 as in training); an unknown setting is a one-line error."""
    lightning_log = logging.getLogger("lightning.pytorch")
    level = lightning_log.level
    lightning_log.setLevel(logging.WARNING)  # not the Trainer's "GPU available: ..." lines
    try:
        trainer = Trainer(
            accelerator=device.type,
            devices=1,
            precision=precision,
            logger=False,
            enable_checkpointing=False,
            enable_progress_bar=False,
            enable_model_summary=False,
        )
    except (ValueError, MisconfigurationException) as error:
        raise MulvprlError(f"precision={precision!r}: {str(error).splitlines()[0]}") from None
    finally:
        lightning_log.setLevel(level)
    return trainer.precision_plugin


def predict_batches(
    module: LightningModule,
    datamodule: NavigationDataModule,
    split: str,
    device: str | torch.device = "cpu",
    precision: str | int = "32-true",
) -> Iterator[tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]]:
    """Each batch of `split` (its common test frames) with the outputs of `module` (in eval mode)
    on it, run as Lightning's test loop runs it: moved to `device`, under the precision plugin of
    the trainer precision `precision`, without gradients.

    The caller's work on each batch runs inside the same no-grad and forward context (metrics
    updated under autocast, as in a test step). The plugin and the module are set up at the call,
    so an unknown precision fails before the first batch is asked for.
    """
    device = torch.device(device)
    plugin = precision_plugin(precision, device)
    module = plugin.convert_module(module.to(device)).eval()
    return _predict(module, plugin, datamodule.float_batches(split, device))


def _predict(
    module: LightningModule, plugin: Precision, batches: Iterable[dict[str, torch.Tensor]]
) -> Iterator[tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]]:
    with torch.no_grad():
        for batch in batches:
            batch = plugin.convert_input(batch)
            with plugin.forward_context():
                yield batch, module(batch["frames"])


def evaluate(
    module: LightningModule,
    datamodule: NavigationDataModule,
    split: str = TESTING,
    device: str | torch.device = "cpu",
    precision: str | int = "32-true",
    epsilons: tuple[float, ...] = DEFAULT_EPSILONS,
) -> Evaluation:
    """Run `module` (in eval mode) over the common test frames of `split` and measure it.

    The metric references (constant steering, majority class) come from the training split, as
    in the training app's test; on simulator data the split's distances ahead add the collision
    head's false alarms on free steering frames, as there too.
    """
    if split not in EVAL_SPLITS:
        raise MulvprlError(f"split={split!r}: expected one of {list(EVAL_SPLITS)}")
    device = torch.device(device)
    predictions = predict_batches(module, datamodule, split, device, precision)
    references = datamodule.train_label_stats()
    distance_ahead = datamodule.distance_ahead(split)

    batches: list[dict[str, torch.Tensor]] = []
    captured: list[dict[str, torch.Tensor]] = []
    hook = _capture_projections(module, captured)
    metrics: NavigationMetrics | None = None
    try:
        for batch, outputs in predictions:
            if metrics is None:
                metrics = _metrics(outputs, epsilons, references, distance_ahead, device)
            metrics.update(outputs, batch)
            batches.append(_per_sample(outputs, batch))
    finally:
        if hook is not None:
            hook.remove()
    if metrics is None:
        raise MulvprlError(f"split={split!r}: the split has no samples")
    values = {k: float(v) for k, v in metrics.compute().items()}
    predictions = _collect(batches, captured, split, datamodule)
    confusion = collision_confusion(predictions)
    return Evaluation(predictions, values, confusion, references, distance_ahead)


def collision_confusion(predictions: SplitPredictions) -> np.ndarray | None:
    """[[tn, fp], [fn, tp]] over the collision samples, p ≥ 0.5 counted as a predicted collision,
    as the metrics count it (`mulvprl.metrics.COLLISION_THRESHOLD`; torchmetrics' confusion matrix
    would count p = 0.5 as no collision); None without a collision head."""
    coll = (predictions.task == COLL) & np.isfinite(predictions.coll_prob)
    if not coll.any():
        return None
    truth = predictions.label[coll] >= 0.5  # 0/1 labels
    positive = predictions.coll_prob[coll] >= COLLISION_THRESHOLD
    return np.array(
        [
            [np.sum(~truth & ~positive), np.sum(~truth & positive)],
            [np.sum(truth & ~positive), np.sum(truth & positive)],
        ],
        dtype=np.int64,
    )


def _metrics(
    outputs: dict[str, torch.Tensor],
    epsilons: tuple[float, ...],
    references: dict[str, float],
    distance_ahead: list[np.ndarray] | None,
    device: torch.device,
) -> NavigationMetrics:
    tasks = tuple(t for t in (STEER_KEY, COLL_KEY) if t in outputs)
    if not tasks:
        raise MulvprlError(
            f"outputs {sorted(outputs)}: expected a 'steer' or 'coll' head (is this a stage-I "
            "checkpoint? evaluate the checkpoint of the stage with heads)"
        )
    metrics = NavigationMetrics(tasks, tuple(epsilons)).to(device)
    metrics.set_references(references["steer_mean"], references["coll_majority"])
    metrics.set_distance_ahead(distance_ahead)
    return metrics


def _capture_projections(
    module: torch.nn.Module, captured: list[dict[str, torch.Tensor]]
) -> torch.utils.hooks.RemovableHandle | None:
    """Keep the backbone's {task: (B, D)} projections of each batch without a second pass."""
    backbone = getattr(module, "backbone", None)
    if not isinstance(backbone, torch.nn.Module):
        return None

    def keep(_module: torch.nn.Module, _inputs: tuple, output: object) -> None:
        if isinstance(output, dict) and all(
            isinstance(v, torch.Tensor) and v.dim() == 2 for v in output.values()
        ):
            captured.append({k: v.float().cpu() for k, v in output.items()})

    return backbone.register_forward_hook(keep)


def _per_sample(outputs: dict[str, torch.Tensor], batch: dict[str, torch.Tensor]) -> dict:
    n = len(batch["label"])
    nan = torch.full((n,), float("nan"))
    keys = ("experiment", "index", "task", "label", "mirrored")
    return {
        **{k: batch[k].cpu() for k in keys},
        STEER_KEY: outputs[STEER_KEY].float().cpu() if STEER_KEY in outputs else nan,
        "coll_prob": torch.sigmoid(outputs[COLL_KEY].float()).cpu() if COLL_KEY in outputs else nan,
    }


def _collect(
    batches: list[dict], captured: list[dict], split: str, datamodule: NavigationDataModule
) -> SplitPredictions:
    joined = {k: torch.cat([b[k] for b in batches]).numpy() for k in batches[0]}
    projections = {}
    if len(captured) == len(batches):
        projections = {t: torch.cat([c[t] for c in captured]).numpy() for t in captured[0]}
    return SplitPredictions(
        split=split,
        trajectories=[t.name for t in read_split(datamodule.root, split)],
        projections=projections,
        **joined,
    )
