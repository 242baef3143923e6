"""The protocol's statistics: Holm's correction and the seeds × frames bootstrap interval."""

from __future__ import annotations

import numpy as np
import pytest

from mulvprl.compare.stats import bootstrap_difference, holm, rmse


def test_holm_matches_a_hand_computed_example() -> None:
    # sorted: 0.005·4 = 0.02, 0.01·3 = 0.03, 0.03·2 = 0.06, 0.04·1 = 0.04 → raised to 0.06
    adjusted = holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(adjusted, [0.03, 0.06, 0.06, 0.02])


def test_holm_caps_at_one_and_keeps_a_single_p_value() -> None:
    np.testing.assert_allclose(holm([0.5, 0.6]), [1.0, 1.0])
    np.testing.assert_allclose(holm([0.02]), [0.02])
    assert holm([]).shape == (0,)


def systems(seeds: int, frames: int, shift: float, rng: np.random.Generator) -> tuple:
    """Two systems' per-frame values: a shared frame difficulty, seed offsets, frame noise."""
    difficulty = rng.normal(0.5, 0.2, frames)
    a = difficulty + rng.normal(0, 0.02, (seeds, 1)) + rng.normal(0, 0.1, (seeds, frames)) + shift
    b = difficulty + rng.normal(0, 0.02, (seeds, 1)) + rng.normal(0, 0.1, (seeds, frames))
    return a, b


def test_bootstrap_interval_covers_the_known_difference() -> None:
    rng = np.random.default_rng(1)
    a, b = systems(3, 400, 0.2, rng)
    result = bootstrap_difference(a, b, seed=0)
    assert result.low < 0.2 < result.high
    assert result.low < result.estimate < result.high
    assert result.estimate == pytest.approx(a.mean() - b.mean())
    assert result.p_value == pytest.approx(1 / 2000)  # every replicate is above zero


def test_bootstrap_interval_shrinks_with_more_seeds_and_frames() -> None:
    rng = np.random.default_rng(2)
    small = bootstrap_difference(*systems(2, 50, 0.1, rng), seed=0)
    large = bootstrap_difference(*systems(8, 800, 0.1, rng), seed=0)
    assert large.high - large.low < 0.5 * (small.high - small.low)


def test_no_difference_gives_a_large_p_value_and_an_interval_around_zero() -> None:
    rng = np.random.default_rng(3)
    a, b = systems(3, 300, 0.0, rng)
    result = bootstrap_difference(a, b, seed=0)
    assert result.low < 0.0 < result.high
    assert result.p_value > 0.05


def test_shared_frames_make_a_paired_comparison() -> None:
    # b is a on the same frames, 0.05 lower, and the seeds agree: the large frame-to-frame spread
    # must not widen the interval (the frames are resampled once for both systems).
    rng = np.random.default_rng(4)
    a = np.tile(rng.normal(0.0, 1.0, 500), (3, 1))
    result = bootstrap_difference(a, a - 0.05, seed=0)
    assert result.low == pytest.approx(0.05) and result.high == pytest.approx(0.05)


def test_rmse_metric_is_the_seed_mean_of_per_seed_rmse() -> None:
    rng = np.random.default_rng(5)
    a, b = rng.random((3, 100)), rng.random((2, 100))
    result = bootstrap_difference(a, b, metric=rmse, n_boot=200, seed=0)
    expected = np.sqrt(a.mean(axis=1)).mean() - np.sqrt(b.mean(axis=1)).mean()
    assert result.estimate == pytest.approx(expected)


def test_bootstrap_is_seeded() -> None:
    rng = np.random.default_rng(6)
    a, b = systems(3, 100, 0.05, rng)
    assert bootstrap_difference(a, b, seed=7) == bootstrap_difference(a, b, seed=7)


def test_bootstrap_rejects_different_frames() -> None:
    with pytest.raises(ValueError, match="same frames"):
        bootstrap_difference(np.zeros((2, 10)), np.zeros((2, 11)))
