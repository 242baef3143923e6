"""Simulated evaluations shaped like ours, to test the statistical procedures on.

Offline: 600 steering test frames from 5 trajectories of 120 (a trajectory effect and a frame
difficulty shared by both systems), a training-seed offset, a seed × trajectory interaction and
frame noise; a seed that did not learn is a large offset. Flights: 4 worlds × 5 flight seeds,
success on the logit scale from the world (shared), the seed and the system; a failed seed never
succeeds; rates pile up at 0 and 1.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import expit

TRAJECTORIES, PER_TRAJECTORY = 5, 120
FRAMES = TRAJECTORIES * PER_TRAJECTORY
CLUSTERS = np.repeat(np.arange(TRAJECTORIES), PER_TRAJECTORY)
SEED_SD, SEED_TRAJECTORY_SD, FRAME_SD = 0.04, 0.02, 0.1
FAILED_OFFSET = 0.5  # a seed that did not learn: its error is this much higher
# The sd of a seed's mean over the 600 frames (what the verdict sees).
SEED_MEAN_SD = math.sqrt(SEED_SD**2 + SEED_TRAJECTORY_SD**2 / TRAJECTORIES + FRAME_SD**2 / FRAMES)
# Paired arms share stage I: a seed's offset is shared, stage II adds its own.
STAGE2_SD = 0.015
PAIRED_DIFFERENCE_SD = math.sqrt(
    2 * (STAGE2_SD**2 + SEED_TRAJECTORY_SD**2 / TRAJECTORIES + FRAME_SD**2 / FRAMES)
)
WORLDS, FLIGHTS = 4, 5


def frames(
    rng: np.random.Generator,
    sims: int,
    seeds: int,
    shift: float = 0.0,
    failed: float = 0.0,
    paired: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """(sims, seeds, FRAMES) per-frame values of systems a and b on the same frames; a is higher
    by `shift`; each seed of either fails with probability `failed` (the null stays true)."""
    shared = rng.normal(0, 0.1, (sims, 1, TRAJECTORIES))[..., CLUSTERS]
    shared = 0.5 + shared + rng.normal(0, 0.2, (sims, 1, FRAMES))
    stage1 = rng.normal(0, SEED_SD, (sims, seeds, 1))

    def arm(offset: float) -> np.ndarray:
        seed = (
            stage1 + rng.normal(0, STAGE2_SD, stage1.shape)
            if paired
            else (rng.normal(0, SEED_SD, (sims, seeds, 1)))
        )
        interaction = rng.normal(0, SEED_TRAJECTORY_SD, (sims, seeds, TRAJECTORIES))[..., CLUSTERS]
        noise = rng.normal(0, FRAME_SD, (sims, seeds, FRAMES))
        fail = (rng.random((sims, seeds, 1)) < failed) * FAILED_OFFSET
        return shared + offset + seed + interaction + noise + fail

    return arm(shift), arm(0.0)


def flight_rates(
    rng: np.random.Generator,
    sims: int,
    seeds: int,
    logit_shift: float = 0.0,
    level: float = 1.5,
    failed: float = 0.1,
) -> tuple[np.ndarray, np.ndarray]:
    """(sims, seeds, WORLDS) success rates over FLIGHTS flight seeds of procedures a and b in the
    same worlds; a is better by `logit_shift`; a seed fails (rate 0) with probability `failed`."""
    world = rng.normal(0, 1.0, (sims, 1, WORLDS))

    def arm(shift: float) -> np.ndarray:
        p = expit(level + shift + world + rng.normal(0, 0.7, (sims, seeds, 1)))
        p = np.where(rng.random((sims, seeds, 1)) < failed, 0.0, p)
        return rng.binomial(FLIGHTS, p) / FLIGHTS

    return arm(logit_shift), arm(0.0)


def rate(rejected: np.ndarray) -> float:
    return float(np.mean(rejected))
