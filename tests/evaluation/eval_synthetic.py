"""Synthetic predictions with known structure, for the picture and map tests."""

from __future__ import annotations

import numpy as np

from mulvprl.evaluation import SplitPredictions
from mulvprl.tasks import COLL, STEER


def synthetic_predictions(n: int = 80, seed: int = 0) -> SplitPredictions:
    """Three steering trajectories and one collision trajectory; projections that encode the
    label (steering → angle on a circle, collision → one of two clusters), plus noise."""
    rng = np.random.default_rng(seed)
    task = np.where(np.arange(n) < 3 * n // 4, STEER, COLL)
    experiment = np.minimum(np.arange(n) // (n // 4), 3)
    index = np.arange(n) - experiment * (n // 4)
    steer_label = np.sin(index / 4.0 + experiment) * 0.8
    label = np.where(task == STEER, steer_label, index % 2).astype(np.float32)
    angle = label * np.pi / 2
    steer_proj = np.zeros((n, 16))
    steer_proj[:, 0], steer_proj[:, 1] = np.cos(angle), np.sin(angle)
    coll_proj = np.zeros((n, 16))
    coll_proj[:, 2] = np.where(label > 0.5, 1.0, -1.0)
    noise = 0.02 * rng.normal(size=(2, n, 16))
    return SplitPredictions(
        split="testing",
        trajectories=["steer001", "steer002", "steer003", "collision001"],
        experiment=experiment,
        index=index,
        task=task,
        label=label,
        mirrored=np.zeros(n, dtype=bool),
        steer=(label + 0.1 * rng.normal(size=n)).astype(np.float32),
        coll_prob=rng.uniform(size=n).astype(np.float32),
        projections={"steer": steer_proj + noise[0], "coll": coll_proj + noise[1]},
    )
