"""What mulvprl-eval writes: metrics.json (paper tables' numbers), predictions.csv and, on
simulator data, free_views.csv."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from mulvprl.datamodules import frames_record
from mulvprl.evaluation.predict import Evaluation, SplitPredictions
from mulvprl.metrics import FREE_AHEAD_M, distance_table
from mulvprl.tasks import COLL, STEER, TASK_NAMES, TESTING, VALIDATION

# The training app logs the test split as test/*, the validation split as val/*.
SPLIT_PREFIX = {TESTING: "test", VALIDATION: "val"}


def metrics_record(evaluation: Evaluation, epsilons: tuple[float, ...]) -> dict[str, Any]:
    """metrics.json content: `<prefix>/<metric>` exactly as the training app names them, plus
    the scored frames (counts, fingerprint), the acc_ε list, the confusion matrix, the training-set
    references and sample counts."""
    predictions = evaluation.predictions
    prefix = SPLIT_PREFIX[predictions.split]
    values = evaluation.metrics
    record: dict[str, Any] = {f"{prefix}/{k}": v for k, v in sorted(values.items())}
    record |= {f"{prefix}/{k}": v for k, v in scored_frames(predictions).items()}
    record["split"] = predictions.split
    record["samples"] = {
        name: int((predictions.task == task).sum()) for task, name in TASK_NAMES.items()
    }
    acc = {f"{e:g}": values[f"steer_acc_{e:g}"] for e in epsilons if f"steer_acc_{e:g}" in values}
    if acc:
        record["steer_acc_epsilon"] = acc
    if evaluation.confusion is not None:
        (tn, fp), (fn, tp) = evaluation.confusion.tolist()
        record["coll_confusion"] = {
            "matrix": [[tn, fp], [fn, tp]],
            "rows": "true (0 = no collision, 1 = collision)",
            "columns": "predicted at p >= 0.5",
            "tn": tn,
            "fp": fp,
            "fn": fn,
            "tp": tp,
        }
    record["references"] = dict(evaluation.references)
    return record


def scored_frames(predictions: SplitPredictions) -> dict[str, int | str]:
    """Counts per task and fingerprint of the frames scored, as the training app records them."""
    names = [f"{predictions.split}/{name}" for name in predictions.trajectories]
    return frames_record(
        [names[e] for e in predictions.experiment],
        predictions.index,
        predictions.task,
        predictions.label,
    )


def write_predictions_csv(predictions: SplitPredictions, path: Path) -> Path:
    """One row per sample: trajectory, frame, task, label, prediction (steering value or
    collision probability; empty without that head), mirrored."""
    names = np.asarray(predictions.trajectories, dtype=object)[predictions.experiment]
    tasks = np.where(predictions.task == STEER, TASK_NAMES[STEER], TASK_NAMES[COLL])
    # str of a float32 scalar is its shortest exact form (0.123, not 0.12300000339746475).
    prediction = ["" if np.isnan(p) else str(p) for p in predictions.prediction.astype(np.float32)]
    labels = [str(v) for v in predictions.label.astype(np.float32)]
    path = Path(path)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["trajectory", "frame", "task", "label", "prediction", "mirrored"])
        writer.writerows(
            zip(
                names,
                predictions.index.tolist(),
                tasks,
                labels,
                prediction,
                predictions.mirrored.astype(int).tolist(),
                strict=True,
            )
        )
    return path


def write_free_views_csv(
    predictions: SplitPredictions, distance_ahead: list[np.ndarray] | None, path: Path
) -> Path | None:
    """One row per steering sample: trajectory, frame, distance_ahead_m (at the recorded pose),
    coll_prob, and free (1 where more than FREE_AHEAD_M is free ahead: the frames that
    coll_false_alarm_free counts), so that a collision head's false alarms can be traced to
    trajectories and distances. None (nothing written) without distances or a collision head."""
    steer = (predictions.task == STEER) & np.isfinite(predictions.coll_prob)
    if not distance_ahead or not steer.any():
        return None
    experiment, index = predictions.experiment[steer], predictions.index[steer]
    ahead = distance_table(distance_ahead)[experiment, index]
    names = np.asarray(predictions.trajectories, dtype=object)[experiment]
    prob = predictions.coll_prob[steer].astype(np.float32)
    path = Path(path)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["trajectory", "frame", "distance_ahead_m", "coll_prob", "free"])
        writer.writerows(
            zip(
                names,
                index.tolist(),
                [f"{d:.3f}" for d in ahead],
                [str(p) for p in prob],
                (ahead > FREE_AHEAD_M).astype(int).tolist(),
                strict=True,
            )
        )
    return path
