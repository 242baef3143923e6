"""Calibration of the statistical procedures by simulation (EVIDENCE.md: a procedure is tested by
simulation before it is trusted), ≥ 2,000 simulations each, on data shaped like ours
(tests/compare/simulated.py). Under a true null the verdict rejects at most 7 % at α 0.05, its
intervals cover at least 93 %, and a true effect of the minimal detectable size is found in at
least 70 % of the simulations. Run by `make test-slow`; each prints what it measured."""

from __future__ import annotations

import numpy as np
import pytest
import simulated
from scipy import stats
from scipy.special import expit

from mulvprl.compare.flight_stats import aggregate_mean, stratified_bootstrap
from mulvprl.compare.stats import (
    bootstrap_difference,
    hierarchical_bootstrap,
    independent_seeds,
    minimal_detectable_difference,
    paired_arrays,
    paired_seeds,
    welch_arrays,
)

pytestmark = pytest.mark.slow
SIMS, CHUNK = 4000, 500
LEVEL = 0.0  # flights: a logit level with room for an effect of the MDD at 3 seeds


def seed_means(seeds: int, shift: float = 0.0, failed: float = 0.0, paired: bool = False, seed=0):
    """(SIMS, seeds) seed means of a and b over the 600 clustered frames, made in chunks."""
    rng = np.random.default_rng(seed)
    chunks = [
        simulated.frames(rng, CHUNK, seeds, shift, failed, paired) for _ in range(SIMS // CHUNK)
    ]
    return (np.concatenate([c[i].mean(axis=-1) for c in chunks]) for i in (0, 1))


def covered(low: np.ndarray, high: np.ndarray, truth: float) -> float:
    return simulated.rate((low < truth) & (truth < high))


@pytest.mark.parametrize("failed", [0.0, 0.1])
@pytest.mark.parametrize("seeds", [3, 5, 10])
def test_welch_holds_its_level_and_covers(seeds: int, failed: float) -> None:
    a, b = seed_means(seeds, failed=failed, seed=seeds)
    _, low, high, p, _ = welch_arrays(a, b)
    rejected, coverage = simulated.rate(p < 0.05), covered(low, high, 0.0)
    print(f"Welch, {seeds} seeds, failed {failed}: rejects {rejected:.3f}, covers {coverage:.3f}")
    assert rejected <= 0.07 and coverage >= 0.93


@pytest.mark.parametrize("seeds", [3, 5, 10])
def test_welch_finds_the_minimal_detectable_difference(seeds: int) -> None:
    shift = minimal_detectable_difference(seeds, simulated.SEED_MEAN_SD)
    a, b = seed_means(seeds, shift=shift, seed=20 + seeds)
    _, low, high, p, _ = welch_arrays(a, b)
    rejected, coverage = simulated.rate(p < 0.05), covered(low, high, shift)
    print(
        f"Welch, {seeds} seeds, shift = MDD {shift:.4f}: rejects {rejected:.3f}, "
        f"covers {coverage:.3f}"
    )
    assert rejected >= 0.7 and coverage >= 0.93


@pytest.mark.parametrize("seeds", [3, 5, 10])
def test_paired_t_holds_its_level_covers_and_finds_its_mdd(seeds: int) -> None:
    a, b = seed_means(seeds, paired=True, seed=30 + seeds)
    _, low, high, p, _ = paired_arrays(a, b)
    null, null_cover = simulated.rate(p < 0.05), covered(low, high, 0.0)
    shift = minimal_detectable_difference(seeds, simulated.PAIRED_DIFFERENCE_SD, paired=True)
    a, b = seed_means(seeds, shift=shift, paired=True, seed=40 + seeds)
    _, low, high, p, _ = paired_arrays(a, b)
    found, cover = simulated.rate(p < 0.05), covered(low, high, shift)
    print(
        f"paired t, {seeds} seeds: null rejects {null:.3f}, covers {null_cover:.3f}; "
        f"shift = MDD {shift:.4f}: rejects {found:.3f}, covers {cover:.3f}"
    )
    assert null <= 0.07 and null_cover >= 0.93 and found >= 0.7 and cover >= 0.93


@pytest.mark.parametrize("seeds", [3, 5, 10])
def test_exact_sign_flip_holds_its_level(seeds: int) -> None:
    a, b = seed_means(seeds, paired=True, failed=0.1, seed=50 + seeds)
    p = np.array([paired_seeds(x, y, test="sign-flip").p_value for x, y in zip(a, b, strict=True)])
    print(
        f"sign-flip, {seeds} pairs: rejects {simulated.rate(p < 0.05):.3f} "
        f"(least p {2 / 2**seeds:.3g})"
    )
    assert simulated.rate(p < 0.05) <= 0.07
    if seeds <= 5:  # 2 / 2^n > 0.05: it cannot reject, whatever the data
        assert simulated.rate(p < 0.05) == 0.0


def test_the_old_bootstrap_rejects_a_true_null_far_above_its_level_at_three_seeds() -> None:
    rng = np.random.default_rng(60)
    a, b = simulated.frames(rng, 2000, 3)
    pairs = enumerate(zip(a, b, strict=True))
    old = np.array([bootstrap_difference(x, y, n_boot=300, seed=i).p_value for i, (x, y) in pairs])
    _, _, _, p, _ = welch_arrays(a.mean(axis=-1), b.mean(axis=-1))
    print(
        f"3 seeds, null: old bootstrap rejects {simulated.rate(old < 0.05):.3f}, "
        f"Welch {simulated.rate(p < 0.05):.3f}"
    )
    assert simulated.rate(old < 0.05) > 0.1
    assert simulated.rate(p < 0.05) <= 0.07


@pytest.mark.parametrize("seeds", [3, 5, 10])
def test_hierarchical_bootstrap_is_only_a_view(seeds: int) -> None:
    # measured and printed: at few seeds a bootstrap over seeds is too narrow, which is why it
    # carries no verdict; it must still beat the old frame bootstrap on clustered frames
    rng = np.random.default_rng(70 + seeds)
    a, b = simulated.frames(rng, 2000, seeds)
    views = [
        hierarchical_bootstrap(x, y, simulated.CLUSTERS, n_boot=500, seed=i)
        for i, (x, y) in enumerate(zip(a, b, strict=True))
    ]
    coverage = covered(np.array([v.low for v in views]), np.array([v.high for v in views]), 0.0)
    print(f"hierarchical bootstrap, {seeds} seeds: covers {coverage:.3f}")
    assert coverage >= {3: 0.7, 5: 0.8, 10: 0.85}[seeds]


@pytest.mark.parametrize("level", [1.5, 4.0])
@pytest.mark.parametrize("seeds", [3, 5, 10])
def test_the_flight_verdicts_hold_their_level(seeds: int, level: float) -> None:
    a, b = simulated.flight_rates(np.random.default_rng(80 + seeds), 2000, seeds, level=level)
    rates = list(zip(a.mean(axis=-1), b.mean(axis=-1), strict=True))
    line = f"flights, {seeds} seeds, logit level {level}:"
    for test in ("welch", "permutation"):
        p = np.array([independent_seeds(x, y, test=test).p_value for x, y in rates])
        line += f" {test} rejects {simulated.rate(p < 0.05):.3f}"
        assert simulated.rate(p < 0.05) <= 0.07, test
    print(line)


@pytest.mark.parametrize("seeds", [5, 10])
def test_the_flight_verdict_finds_its_mdd(seeds: int) -> None:
    # the sd of a seed's suite success rate, and the logit shift that moves its mean by the
    # minimal detectable difference, measured on a large sample of seeds in one set of worlds
    # (at 3 seeds the MDD, about 3.6 seed sds, is more than half the range of a rate)
    rng = np.random.default_rng(90 + seeds)
    world = rng.normal(0, 1.0, (1, 1, simulated.WORLDS))

    def rates(offset: float, n: int, sims: int = 1) -> np.ndarray:
        p = expit(LEVEL + offset + world + rng.normal(0, 0.7, (sims, n, 1)))
        return (rng.binomial(simulated.FLIGHTS, p) / simulated.FLIGHTS).mean(axis=-1)

    sd = float(rates(0.0, 200_000).std())
    mdd = minimal_detectable_difference(seeds, sd)
    big = rng.normal(0, 0.7, (200_000, 1, 1))
    gain = [
        float(expit(LEVEL + s + world + big).mean() - expit(LEVEL + world + big).mean())
        for s in np.arange(0, 6, 0.02)
    ]
    shift = 0.02 * next(i for i, g in enumerate(gain) if g >= mdd)
    pairs = zip(rates(shift, seeds, 2000), rates(0.0, seeds, 2000), strict=True)
    p = np.array([independent_seeds(x, y).p_value for x, y in pairs])
    print(
        f"flights, {seeds} seeds: MDD {mdd:.3f} (seed sd {sd:.3f}) "
        f"found {simulated.rate(p < 0.05):.3f}"
    )
    assert simulated.rate(p < 0.05) >= 0.7


@pytest.mark.parametrize("seeds", [3, 5, 10])
def test_the_flight_bootstrap_draws_whole_seeds(seeds: int) -> None:
    # one procedure's mean success over 4 fixed worlds, against its true mean given those worlds
    # (Gauss–Hermite over the seed effect). A training seed's effect is shared by its worlds:
    # drawing each world's seeds on their own (rliable) is too narrow; drawing whole seeds is a
    # bootstrap of n seed means, too narrow at 3 seeds only. A view: printed, bounded below.
    rng = np.random.default_rng(100 + seeds)
    world = rng.normal(0, 1.0, (1, 1, simulated.WORLDS))
    nodes, weights = np.polynomial.hermite_e.hermegauss(60)
    curve = expit(1.5 + world[0, 0][:, None] + 0.7 * nodes)
    truth = float((curve @ weights / weights.sum()).mean())
    p = expit(1.5 + world + rng.normal(0, 0.7, (2000, seeds, 1)))
    scores = rng.binomial(simulated.FLIGHTS, p) / simulated.FLIGHTS
    line, measured = f"flight bootstrap, {seeds} seeds, covers:", {}
    for shared in (True, False):
        found = [
            stratified_bootstrap(s, aggregate_mean, n_boot=500, seed=i, shared_seeds=shared)
            for i, s in enumerate(scores)
        ]
        low, high = np.array([f.low for f in found]), np.array([f.high for f in found])
        measured[shared] = covered(low, high, truth)
        line += (
            f" whole seeds {measured[shared]:.3f}"
            if shared
            else f", rliable {measured[shared]:.3f}"
        )
    rates = scores.mean(axis=-1)
    half = stats.t.ppf(0.975, seeds - 1) * rates.std(axis=-1, ddof=1) / np.sqrt(seeds)
    line += f", t interval {covered(rates.mean(-1) - half, rates.mean(-1) + half, truth):.3f}"
    print(line)
    assert measured[True] > measured[False]
    assert measured[True] >= {3: 0.7, 5: 0.8, 10: 0.88}[seeds]
