"""Steering and collision metrics of the paper (RMSE, EVA, acc_ε; accuracy, precision, recall, F1),
with the trivial references that say whether a model learned anything at all.

One torchmetrics `MetricCollection` per task for the model's predictions, and one per task for
the references (the training set's steering mean as a constant prediction, its majority class),
so that each collection is updated with one pair of tensors and nothing branches on metric names.

On simulator data whose frames can be placed in their worlds, the collision head is also asked
about the steering flights' free views (`FreeSpaceAlarms`): the collision test frames all face a
wall a few metres away, so a head that sees danger in every long corridor still scores well there.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
import torch.nn.functional as F
import torchmetrics as tm
from torch import nn

from mulvprl.tasks import COLL, COLL_KEY, STEER, STEER_KEY, TASK_NAMES

COLLISION_THRESHOLD = 0.5
# A steering frame with more than this free ahead is free space: twice the simulator's collision
# distance (mulvprl.sim.COLLISION_THRESHOLD, 1 m), so no label noise near the boundary counts.
FREE_AHEAD_M = 2.0


def collision_decisions(prob: torch.Tensor) -> torch.Tensor:
    """0/1 collision predictions, positive where p >= 0.5 as in the paper and DroNet (torchmetrics
    would count only p > threshold positive), as integers so torchmetrics takes them as they are."""
    return (prob >= COLLISION_THRESHOLD).long()


class RegressionAccuracy(tm.Metric):
    """acc_ε = mean(|ŷ − y| < ε) for each ε, the regression accuracy of ViViT+CL / the paper's
    Table 2; computes {"acc_<ε>": value}."""

    full_state_update = False

    def __init__(self, epsilons: tuple[float, ...]) -> None:
        super().__init__()
        self.epsilons = tuple(epsilons)
        self.add_state("hits", default=torch.zeros(len(self.epsilons)), dist_reduce_fx="sum")
        self.add_state("total", default=torch.tensor(0.0), dist_reduce_fx="sum")

    def update(self, preds: torch.Tensor, target: torch.Tensor) -> None:
        error = (preds - target).abs()
        self.hits += torch.stack([(error < e).sum() for e in self.epsilons])
        self.total += target.numel()

    def compute(self) -> dict[str, torch.Tensor]:
        return {f"acc_{e:g}": self.hits[i] / self.total for i, e in enumerate(self.epsilons)}


def distance_table(per_experiment: Sequence[np.ndarray]) -> np.ndarray:
    """(experiments, longest) array of the distances ahead, NaN-padded: indexed by a sample's
    (experiment, frame index)."""
    table = np.full((len(per_experiment), max(map(len, per_experiment))), np.nan)
    for row, distance in zip(table, per_experiment, strict=True):
        row[: len(distance)] = distance
    return table


class FreeSpaceAlarms(tm.Metric):
    """The collision head on free views: over the frames given (steering frames with more than
    FREE_AHEAD_M ahead), the share predicted a collision (p >= 0.5, `collision_decisions`) and the
    mean probability; computes {"false_alarm_free", "p_free_mean", "free_frames"}."""

    full_state_update = False

    def __init__(self) -> None:
        super().__init__()
        self.add_state("frames", default=torch.tensor(0.0), dist_reduce_fx="sum")
        self.add_state("alarms", default=torch.tensor(0.0), dist_reduce_fx="sum")
        self.add_state("prob_sum", default=torch.tensor(0.0), dist_reduce_fx="sum")

    def update(self, prob: torch.Tensor) -> None:
        self.frames += prob.numel()
        self.alarms += collision_decisions(prob).sum()
        self.prob_sum += prob.sum()

    def compute(self) -> dict[str, torch.Tensor]:
        return {
            "false_alarm_free": self.alarms / self.frames,
            "p_free_mean": self.prob_sum / self.frames,
            "free_frames": self.frames,
        }


def _collection(metrics: dict[str, tm.Metric], prefix: str) -> tm.MetricCollection:
    # No compute groups: they merge metrics of one type whose states happen to be equal after the
    # first batch, which two acc_ε or two counts could be by chance.
    return tm.MetricCollection(metrics, prefix=prefix, compute_groups=False)


class NavigationMetrics(nn.Module):
    """Metrics over a mixed batch: steering metrics on steering samples, collision metrics on
    collision samples. Tasks without a head, or without samples in the split, are left out;
    `references=False` leaves out the references (which need the training split's statistics,
    `set_references`). With a collision head and the split's distances ahead
    (`set_distance_ahead`), also the false alarms on free steering frames (`FreeSpaceAlarms`,
    as coll_false_alarm_free, coll_p_free_mean, coll_free_frames)."""

    def __init__(
        self,
        tasks: tuple[str, ...],
        epsilons: tuple[float, ...] = (0.05, 0.1, 0.2),
        references: bool = True,
    ) -> None:
        super().__init__()
        self.tasks = tuple(t for t in TASK_NAMES.values() if t in tasks)
        model: dict[str, tm.MetricCollection] = {}
        reference: dict[str, tm.MetricCollection] = {}
        if STEER_KEY in self.tasks:
            model[STEER_KEY] = _collection(
                {
                    "mse": tm.MeanSquaredError(),
                    "rmse": tm.MeanSquaredError(squared=False),
                    "eva": tm.ExplainedVariance(),
                    "acc": RegressionAccuracy(tuple(epsilons)),
                },
                "steer_",
            )
            reference[STEER_KEY] = _collection(
                {"rmse_constant": tm.MeanSquaredError(squared=False)}, "steer_"
            )
        if COLL_KEY in self.tasks:
            model[COLL_KEY] = _collection(
                {
                    "acc": tm.classification.BinaryAccuracy(),
                    "precision": tm.classification.BinaryPrecision(),
                    "recall": tm.classification.BinaryRecall(),
                    "f1": tm.classification.BinaryF1Score(),
                },
                "coll_",
            )
            self.coll_bce = tm.MeanMetric()
            reference[COLL_KEY] = _collection(
                {"acc_majority": tm.classification.BinaryAccuracy()}, "coll_"
            )
            self.free_space = FreeSpaceAlarms()
        self.model = nn.ModuleDict(model)
        self.references = nn.ModuleDict(reference if references else {})
        # Training-set references: the steering mean and the majority collision class.
        self.register_buffer("steer_mean", torch.tensor(0.0), persistent=False)
        self.register_buffer("coll_majority", torch.tensor(0.0), persistent=False)
        # (experiments, frames): distance ahead of frame `index` of experiment `experiment` of the
        # split being measured, NaN past each experiment's end; empty: not known.
        self.register_buffer("ahead", torch.empty(0, 0), persistent=False)

    def set_references(self, steer_mean: float, coll_majority: int) -> None:
        self.steer_mean.fill_(steer_mean)
        self.coll_majority.fill_(coll_majority)

    def set_distance_ahead(self, per_experiment: Sequence[np.ndarray] | None) -> None:
        """The distance ahead (m) of every frame of the split the next updates come from, one
        array per experiment in the batches' `experiment` order (None: unknown, no free-space
        metrics)."""
        if not per_experiment:
            self.ahead = torch.empty(0, 0, device=self.ahead.device)
            return
        table = distance_table(per_experiment)
        self.ahead = torch.as_tensor(table, dtype=torch.float32, device=self.ahead.device)

    def update(self, outputs: dict[str, torch.Tensor], batch: dict[str, torch.Tensor]) -> None:
        label, task = batch["label"], batch["task"]
        steer, coll = task == STEER, task == COLL
        if STEER_KEY in self.model and steer.any():
            y, y_hat = label[steer], outputs[STEER_KEY][steer].float()
            self.model[STEER_KEY].update(y_hat, y)
            if STEER_KEY in self.references:
                self.references[STEER_KEY].update(self.steer_mean.expand_as(y), y)
        if COLL_KEY in self.model and coll.any():
            y, logit = label[coll], outputs[COLL_KEY][coll].float()
            self.coll_bce.update(F.binary_cross_entropy_with_logits(logit, y, reduction="none"))
            self.model[COLL_KEY].update(collision_decisions(torch.sigmoid(logit)), y.long())
            if COLL_KEY in self.references:
                self.references[COLL_KEY].update(self.coll_majority.long().expand_as(y), y.long())
        if COLL_KEY in self.model and self.ahead.numel():
            # Updated on every batch (maybe with none), so every process computes and syncs it.
            ahead = self.ahead[batch["experiment"], batch["index"]]
            free = steer & (ahead > FREE_AHEAD_M)
            self.free_space.update(torch.sigmoid(outputs[COLL_KEY][free].float()))

    def compute(self) -> dict[str, torch.Tensor]:
        """Values of the metrics that saw samples (torchmetrics syncs them across processes)."""
        values: dict[str, torch.Tensor] = {}
        for task in self.tasks:
            if not _updated(self.model[task]):
                continue
            values.update(self.model[task].compute())
            if task == COLL_KEY:
                values["coll_bce"] = self.coll_bce.compute()
            if task in self.references:
                values.update(self.references[task].compute())
        if COLL_KEY in self.model and self.free_space.update_called:
            free = self.free_space.compute()
            if free["free_frames"] > 0:
                values.update({f"coll_{k}": v for k, v in free.items()})
        # The loss over the whole split, each task weighted 1 (what checkpoint selection compares).
        values["loss"] = values.get("steer_mse", 0.0) + values.get("coll_bce", 0.0)
        return values

    def reset(self) -> None:
        for collection in [*self.model.values(), *self.references.values()]:
            collection.reset()
        if COLL_KEY in self.model:
            self.coll_bce.reset()
            self.free_space.reset()


def _updated(collection: tm.MetricCollection) -> bool:
    return all(metric.update_called for metric in collection.values())
