"""The protocol's statistics at the unit of the claim: the seed-level verdicts against scipy, their
degenerate cases, power, Holm, the hierarchical bootstrap, and (fast) simulations of each
procedure; the ≥ 2,000-simulation calibration is in test_compare_stats_calibration.py."""

from __future__ import annotations

import gc
import math

import numpy as np
import pytest
import simulated
from scipy import stats
from statsmodels.stats.multitest import multipletests
from statsmodels.stats.power import TTestIndPower

from mulvprl.compare.stats import (
    bootstrap_difference,
    compare_frames,
    far_seeds,
    hierarchical_bootstrap,
    holm,
    independent_seeds,
    minimal_detectable_difference,
    paired_seeds,
    permutation_p,
    rmse,
    seed_power,
    sign_flip_p,
    smallest_p,
    welch_arrays,
    welch_power,
)

# --- against scipy ---------------------------------------------------------------------------


def test_welch_matches_scipy_and_a_direct_computation() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(0.3, 0.04, 3), rng.normal(0.25, 0.02, 5)
    result = independent_seeds(a, b)
    reference = stats.ttest_ind(a, b, equal_var=False)
    interval = reference.confidence_interval(0.95)
    assert result.p_value == pytest.approx(reference.pvalue)
    assert result.df == pytest.approx(reference.df)
    assert (result.low, result.high) == pytest.approx((interval.low, interval.high))
    va, vb = a.var(ddof=1) / 3, b.var(ddof=1) / 5
    df = (va + vb) ** 2 / (va**2 / 2 + vb**2 / 4)  # Welch–Satterthwaite
    half = stats.t.ppf(0.975, df) * math.sqrt(va + vb)
    d = a.mean() - b.mean()
    assert (result.estimate, result.low, result.high) == pytest.approx((d, d - half, d + half))
    assert result.test == "Welch t" and result.n == "n = 3 + 5 training seeds"


def test_welch_arrays_is_vectorised_over_simulations() -> None:
    rng = np.random.default_rng(1)
    a, b = rng.random((50, 4)), rng.random((50, 6))
    _, _, _, p, df = welch_arrays(a, b)
    reference = stats.ttest_ind(a, b, axis=-1, equal_var=False)
    np.testing.assert_allclose(p, reference.pvalue)
    np.testing.assert_allclose(df, reference.df)


def test_paired_t_matches_scipy() -> None:
    rng = np.random.default_rng(2)
    a = rng.normal(0.3, 0.04, 5)
    b = a - rng.normal(0.01, 0.01, 5)
    result = paired_seeds(a, b)
    reference = stats.ttest_rel(a, b)
    interval = reference.confidence_interval(0.95)
    assert result.p_value == pytest.approx(reference.pvalue)
    assert (result.low, result.high) == pytest.approx((interval.low, interval.high))
    assert result.df == 4 and result.n == "n = 5 paired training seeds"


@pytest.mark.parametrize("n", [3, 5, 8])
def test_exact_sign_flip_matches_scipy_permutation_test(n: int) -> None:
    rng = np.random.default_rng(n)
    a, b = rng.normal(0, 1, n), rng.normal(0.5, 1, n)
    reference = stats.permutation_test(
        (a, b),
        lambda x, y, axis: np.mean(x - y, axis=axis),
        permutation_type="samples",
        vectorized=True,
        n_resamples=np.inf,
    )
    assert sign_flip_p(a - b) == pytest.approx(reference.pvalue)
    assert paired_seeds(a, b, test="sign-flip").p_value == pytest.approx(reference.pvalue)


@pytest.mark.parametrize(("na", "nb"), [(3, 3), (3, 5), (5, 5)])
def test_exact_permutation_matches_scipy_permutation_test(na: int, nb: int) -> None:
    rng = np.random.default_rng(na * 10 + nb)
    a, b = rng.normal(0.4, 1, na), rng.normal(0, 1, nb)
    reference = stats.permutation_test(
        (a, b),
        lambda x, y, axis: np.mean(x, axis=axis) - np.mean(y, axis=axis),
        permutation_type="independent",
        vectorized=True,
        n_resamples=np.inf,
    )
    assert permutation_p(a, b) == pytest.approx(reference.pvalue)


def test_smallest_attainable_p_of_the_exact_tests() -> None:
    assert smallest_p("exact sign-flip", 5) == pytest.approx(0.0625)
    assert smallest_p("exact sign-flip", 3) == pytest.approx(0.25)
    assert smallest_p("exact permutation", 3, 3) == pytest.approx(0.1)  # EVIDENCE.md
    assert smallest_p("Welch t", 3, 3) == 0.0
    # the most extreme outcome reaches it
    assert sign_flip_p(np.full(5, 0.1) + np.arange(5) * 1e-3) == pytest.approx(0.0625)
    assert permutation_p(np.array([3.0, 4, 5]), np.array([0.0, 1, 2])) == pytest.approx(0.1)


# --- degenerate cases ------------------------------------------------------------------------


def test_zero_seed_variance_in_both_arms_falls_back_to_the_exact_permutation_test() -> None:
    result = independent_seeds([1.0, 1.0, 1.0], [0.0, 0.0, 0.0])
    assert result.test == "exact permutation"
    assert result.p_value == pytest.approx(0.1) and result.smallest_p == pytest.approx(0.1)
    assert math.isnan(result.low) and math.isnan(result.high)
    assert any("zero seed variance" in note for note in result.notes)
    same = independent_seeds([0.5, 0.5], [0.5, 0.5])
    assert same.p_value == 1.0 and same.estimate == 0.0


def test_zero_variance_of_paired_differences_falls_back_to_sign_flip() -> None:
    a = np.array([0.3, 0.4, 0.5, 0.6, 0.7])
    result = paired_seeds(a, a - 0.05)
    assert result.test == "exact sign-flip" and result.p_value == pytest.approx(0.0625)
    assert result.estimate == pytest.approx(0.05)


def test_fewer_than_two_seeds_gives_no_test_and_says_so() -> None:
    for result in (independent_seeds([0.3], [0.2, 0.25]), paired_seeds([0.3], [0.2])):
        assert math.isnan(result.p_value) and math.isnan(result.low)
        assert any("fewer than 2" in note for note in result.notes)
    assert np.isnan(holm([0.01, math.nan, 0.04])[1])
    np.testing.assert_allclose(holm([0.01, math.nan, 0.04])[[0, 2]], [0.02, 0.04])


def test_a_seed_that_did_not_learn_is_reported_and_kept() -> None:
    a = np.array([0.10, 0.11, 0.105, 0.55])  # seed 3 did not learn
    b = np.array([0.12, 0.13, 0.125, 0.12])
    result = independent_seeds(a, b)
    assert list(far_seeds(a)) == [3]
    assert any("a: 1 of 4 seeds far" in note and "#3" in note for note in result.notes)
    assert result.estimate == pytest.approx(a.mean() - b.mean())  # kept in the mean
    assert result.p_value > 0.05  # the failed seed widens, it does not fake a verdict
    assert list(far_seeds([0.1, 0.1, 0.1])) == [] and list(far_seeds([0.3, 0.31, 0.9])) == [2]
    # ties (MAD = 0): the mean absolute deviation; 2 of 3 tied seeds never make the third far
    assert list(far_seeds([1.0, 1.0, 0.0])) == []
    assert list(far_seeds([1.0, 1.0, 1.0, 1.0, 0.0])) == [4]


def test_bad_input_is_an_error() -> None:
    with pytest.raises(ValueError, match="one finite value per training seed"):
        independent_seeds([[0.1, 0.2]], [0.1, 0.2])
    with pytest.raises(ValueError, match="paired seeds"):
        paired_seeds([0.1, 0.2], [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="test="):
        independent_seeds([0.1, 0.2], [0.1, 0.2], test="mann-whitney")


# --- power, Holm -----------------------------------------------------------------------------


def test_paired_mdd_solves_the_noncentral_t() -> None:
    for n in (3, 10):
        mdd = minimal_detectable_difference(n, 0.04, paired=True)
        nc, crit = mdd / 0.04 * math.sqrt(n), stats.t.ppf(0.975, n - 1)
        achieved = stats.nct.sf(crit, n - 1, nc) + stats.nct.cdf(-crit, n - 1, nc)
        assert achieved == pytest.approx(0.8, abs=1e-4)
    assert minimal_detectable_difference(1, 0.04) == math.inf


@pytest.mark.parametrize("n", [3, 5])
def test_welch_mdd_is_the_power_of_welchs_test(n: int) -> None:
    # exact Welch power against a simulation of welch_arrays; Welch's own df makes the MDD larger
    # than the pooled t's (statsmodels), most at few seeds, and its size below α
    mdd = minimal_detectable_difference(n, 1.0)
    assert welch_power(mdd, n) == pytest.approx(0.8, abs=1e-6)
    rng = np.random.default_rng(n)
    a, b = rng.normal(mdd, 1.0, (20000, n)), rng.normal(0.0, 1.0, (20000, n))
    assert simulated.rate(welch_arrays(a, b)[3] < 0.05) == pytest.approx(0.8, abs=0.015)
    null = simulated.rate(welch_arrays(b, rng.normal(0.0, 1.0, (20000, n)))[3] < 0.05)
    assert null == pytest.approx(welch_power(0.0, n), abs=0.006)
    pooled = TTestIndPower().solve_power(nobs1=n, ratio=1.0, alpha=0.05, power=0.8)
    assert mdd > pooled
    pooled_30 = TTestIndPower().solve_power(nobs1=30, ratio=1.0, alpha=0.05, power=0.8)
    assert minimal_detectable_difference(30, 1.0) == pytest.approx(pooled_30, rel=0.01)


def test_power_says_when_an_exact_test_cannot_reject_after_holm() -> None:
    three = seed_power(3, 0.04, k=4)
    assert not three.exact_can_reject  # 0.1 · 4 > 0.05
    assert "cannot reject anything with Holm over 4 comparisons" in three.sentence
    assert not seed_power(5, 0.04, paired=True).exact_can_reject  # 0.0625 > 0.05
    assert seed_power(6, 0.04, paired=True).exact_can_reject  # 0.03125
    assert not seed_power(6, 0.04, paired=True, k=2).exact_can_reject
    assert seed_power(3, 0.04).mdd == pytest.approx(minimal_detectable_difference(3, 0.04))


def test_holm_matches_statsmodels(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(gc, "collect", lambda: 0)  # multipletests collects on every call
    rng = np.random.default_rng(3)
    for m in (1, 2, 5, 12):
        p = rng.random(m) ** 3
        np.testing.assert_allclose(holm(p), multipletests(p, method="holm")[1])


def test_holm_matches_a_hand_computed_example() -> None:
    # sorted: 0.005·4 = 0.02, 0.01·3 = 0.03, 0.03·2 = 0.06, 0.04·1 = 0.04 → raised to 0.06
    np.testing.assert_allclose(holm([0.01, 0.04, 0.03, 0.005]), [0.03, 0.06, 0.06, 0.02])
    np.testing.assert_allclose(holm([0.5, 0.6]), [1.0, 1.0])
    np.testing.assert_allclose(holm([0.02]), [0.02])
    assert holm([]).shape == (0,)


# --- the hierarchical bootstrap (a view) and compare_frames ----------------------------------


def test_hierarchical_bootstrap_resamples_trajectories_shared_by_both_arms() -> None:
    rng = np.random.default_rng(4)
    a = np.tile(rng.normal(0.0, 1.0, simulated.FRAMES), (3, 1))
    view = hierarchical_bootstrap(a, a - 0.05, simulated.CLUSTERS)
    assert view.low == pytest.approx(0.05) and view.high == pytest.approx(0.05)
    assert view.clusters == 5 and "not a verdict" in view.label


def test_hierarchical_bootstrap_sees_a_system_by_trajectory_effect() -> None:
    # b is better on one trajectory only: resampling trajectories widens the interval, where an
    # i.i.d. frame resample would hide it among 600 frames
    rng = np.random.default_rng(5)
    a = 0.5 + rng.normal(0, 0.01, (5, simulated.FRAMES))
    b = a + np.where(simulated.CLUSTERS == 0, -0.2, 0.0) + rng.normal(0, 0.001, a.shape)
    view = hierarchical_bootstrap(a, b, simulated.CLUSTERS)
    old = bootstrap_difference(a, b)
    assert view.high - view.low > 3 * (old.high - old.low)
    assert view.low < view.estimate < view.high


def test_compare_frames_tests_the_seed_metric() -> None:
    rng = np.random.default_rng(6)
    a, b = rng.random((3, 100)), rng.random((4, 100))
    result = compare_frames(a, b, metric=rmse, clusters=np.repeat(np.arange(5), 20), n_boot=200)
    expected = independent_seeds(np.sqrt(a.mean(axis=1)), np.sqrt(b.mean(axis=1)))
    assert result.verdict == expected
    assert result.view is not None and result.view.estimate == pytest.approx(expected.estimate)
    assert compare_frames(a, a[::-1], paired=True).verdict.paired
    assert compare_frames(a, b).view is None
    with pytest.raises(ValueError, match="same frames"):
        compare_frames(np.zeros((2, 10)), np.zeros((2, 11)))


def test_hierarchical_bootstrap_is_seeded() -> None:
    rng = np.random.default_rng(7)
    a, b = rng.random((3, 60)), rng.random((3, 60))
    clusters = np.repeat(np.arange(3), 20)
    assert hierarchical_bootstrap(a, b, clusters, seed=3) == hierarchical_bootstrap(
        a, b, clusters, seed=3
    )


# --- fast simulations of the procedures (the slow ones repeat them 2,000+ times) -------------


@pytest.mark.parametrize("seeds", [3, 5, 10])
def test_welch_holds_its_level_on_clustered_frames(seeds: int) -> None:
    rng = np.random.default_rng(100 + seeds)
    a, b = simulated.frames(rng, 300, seeds, failed=0.1)
    _, low, high, p, _ = welch_arrays(a.mean(axis=-1), b.mean(axis=-1))
    assert simulated.rate(p < 0.05) <= 0.09  # 300 simulations: 7 % + Monte-Carlo error
    assert simulated.rate((low < 0) & (high > 0)) >= 0.91


def test_welch_detects_the_minimal_detectable_difference() -> None:
    rng = np.random.default_rng(110)
    shift = minimal_detectable_difference(5, simulated.SEED_MEAN_SD)
    a, b = simulated.frames(rng, 300, 5, shift=shift)
    _, low, high, p, _ = welch_arrays(a.mean(axis=-1), b.mean(axis=-1))
    assert simulated.rate(p < 0.05) >= 0.7
    assert simulated.rate((low < shift) & (shift < high)) >= 0.91


def test_paired_t_holds_its_level_and_detects_its_mdd() -> None:
    rng = np.random.default_rng(111)
    a, b = simulated.frames(rng, 300, 3, paired=True)
    p = np.array([paired_seeds(x, y).p_value for x, y in zip(a.mean(-1), b.mean(-1), strict=True)])
    assert simulated.rate(p < 0.05) <= 0.09
    shift = minimal_detectable_difference(3, simulated.PAIRED_DIFFERENCE_SD, paired=True)
    a, b = simulated.frames(rng, 300, 3, shift=shift, paired=True)
    p = np.array([paired_seeds(x, y).p_value for x, y in zip(a.mean(-1), b.mean(-1), strict=True)])
    assert simulated.rate(p < 0.05) >= 0.7


def test_the_old_bootstrap_rejects_a_true_null_too_often_at_three_seeds() -> None:
    # the contrast: the same data through today's bootstrap_difference (seeds and frames i.i.d.)
    rng = np.random.default_rng(112)
    a, b = simulated.frames(rng, 100, 3)
    pairs = enumerate(zip(a, b, strict=True))
    old = np.array([bootstrap_difference(x, y, n_boot=200, seed=i).p_value for i, (x, y) in pairs])
    _, _, _, p, _ = welch_arrays(a.mean(axis=-1), b.mean(axis=-1))
    print(
        f"3 seeds, true null: old bootstrap rejects {simulated.rate(old < 0.05):.0%}, "
        f"Welch {simulated.rate(p < 0.05):.0%}"
    )
    assert simulated.rate(old < 0.05) > 0.1
    assert simulated.rate(p < 0.05) < simulated.rate(old < 0.05)
