"""Statistics of the paper protocol's comparisons: a bootstrap interval for the difference of two
systems' seed-mean metric, resampling seeds and test frames, and Holm's step-down correction.

Seeds of two systems are independent draws, so each system's seeds are resampled on their own;
the test frames are the same for both, so one frame resample is shared (a paired design).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# A metric of per-frame values: reduces the last axis (frames), e.g. RMSE from squared errors.
FrameMetric = Callable[[np.ndarray], np.ndarray]


def rmse(squared_errors: np.ndarray) -> np.ndarray:
    return np.sqrt(squared_errors.mean(axis=-1))


def mean(values: np.ndarray) -> np.ndarray:
    return values.mean(axis=-1)


@dataclass(frozen=True)
class Difference:
    """metric(a) − metric(b) over the seed means, its bootstrap interval at `level`, and the
    two-sided bootstrap p-value of "no difference"."""

    estimate: float
    low: float
    high: float
    p_value: float
    level: float


def bootstrap_difference(
    a: np.ndarray,
    b: np.ndarray,
    metric: FrameMetric = mean,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> Difference:
    """Difference of the seed-mean `metric` of `a` and `b`, each (seeds, frames) of per-frame
    values on the same frames (column j of both is frame j).

    Each replicate draws the frames once (shared by both systems) and the seeds of each system
    with replacement, then takes the mean over the drawn seeds of the metric over the drawn
    frames. Percentile interval; p = 2 · min(P*(d ≤ 0), P*(d ≥ 0)), at least 1 / n_boot.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1] or a.shape[1] == 0:
        raise ValueError(
            f"expected (seeds, frames) arrays on the same frames, got {a.shape}, {b.shape}"
        )
    rng = np.random.default_rng(seed)
    n_frames = a.shape[1]
    # Replicates in chunks of about 2^23 gathered values per system: bounded memory on large tests.
    chunk = max(1, 2**23 // (max(len(a), len(b)) * n_frames))
    replicates = np.concatenate(
        [
            _seed_mean(a, frames, rng, metric) - _seed_mean(b, frames, rng, metric)
            for frames in (
                rng.integers(0, n_frames, size=(min(chunk, n_boot - start), n_frames))
                for start in range(0, n_boot, chunk)
            )
        ]
    )
    estimate = float(metric(a).mean() - metric(b).mean())
    alpha = 1.0 - level
    low, high = np.quantile(replicates, [alpha / 2, 1 - alpha / 2])
    tail = min(np.mean(replicates <= 0.0), np.mean(replicates >= 0.0))
    p_value = float(min(1.0, max(2.0 * tail, 1.0 / n_boot)))
    return Difference(estimate, float(low), float(high), p_value, level)


def _seed_mean(
    values: np.ndarray, frames: np.ndarray, rng: np.random.Generator, metric: FrameMetric
) -> np.ndarray:
    """(n_boot,) seed-mean metric: per seed over each replicate's frames, then over drawn seeds."""
    per_seed = metric(values[:, frames])  # (seeds, n_boot)
    n_seeds, n_boot = per_seed.shape
    drawn = rng.integers(0, n_seeds, size=(n_boot, n_seeds))
    return per_seed[drawn, np.arange(n_boot)[:, None]].mean(axis=1)


def holm(p_values: np.ndarray | list[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (family-wise error rate), in the input order: the k-th
    smallest of m is multiplied by m − k + 1, then made non-decreasing and capped at 1."""
    p = np.asarray(p_values, dtype=float)
    m = len(p)
    if m == 0:
        return p
    order = np.argsort(p, kind="stable")
    scaled = np.minimum(1.0, p[order] * (m - np.arange(m)))
    adjusted = np.empty(m)
    adjusted[order] = np.maximum.accumulate(scaled)
    return adjusted
