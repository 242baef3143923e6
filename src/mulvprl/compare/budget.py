"""How long the paper protocol takes at a step budget, from the throughput screen
(bench/bench_protocol.py: seconds per training step and per evaluation batch of each system).

A job of S steps per stage: S training steps of its first stage; a validation pass every epoch of
it; for a two-stage system, one pass over the training and validation sets that caches the frozen
features (the head's own steps on cached features are negligible); the test pass and the
protocol's prediction pass; and a fixed start-up cost (process, data index, checkpoints).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any


def job_seconds(row: Mapping[str, Any], steps: int, overhead_s: float) -> float:
    """Estimated wall seconds of one run of the system measured in screen `row`."""
    epochs = math.ceil(steps / row["train_batches"])
    eval_batches = epochs * row["val_batches"] + 2 * row["test_batches"]
    if len(row["stages"]) > 1:
        eval_batches += row["train_batches"] + row["val_batches"]
    return overhead_s + steps * row["train_step_s"] + eval_batches * row["eval_batch_s"]


def protocol_seconds(
    rows: Iterable[Mapping[str, Any]],
    steps: int,
    seeds: int,
    mirror_systems: Iterable[str],
    mirror_seeds: int,
    overhead_s: float,
) -> float:
    """Estimated wall seconds of every system × seed plus the mirrored runs, one at a time."""
    by_system = {r["system"]: job_seconds(r, steps, overhead_s) for r in rows}
    mirrored = sum(by_system[s] for s in mirror_systems if s in by_system)
    return seeds * sum(by_system.values()) + mirror_seeds * mirrored
