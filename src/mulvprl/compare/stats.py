"""Statistics at the unit of the claim (docs: shared/EVIDENCE.md).

A claim about a training procedure is about its training seeds, so its verdict is a test on one
number per seed: Welch's t on the seed values of independent arms; a paired t or an exact
sign-flip test where the arms share a checkpoint or a stage I (seed i of one arm is paired with
seed i of the other). The hierarchical bootstrap (seeds, then the test trajectories both systems
share) is a secondary view of the same difference, never a verdict. `seed_power` says up front
what n seeds can detect, and whether an exact test can reject at all after Holm's correction.

The `*_arrays` functions are vectorised over leading axes; the simulations that test these
procedures (tests/compare) run them, so they test the code a single comparison runs.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats
from statsmodels.stats.power import TTestIndPower, TTestPower

# A metric of per-frame values: reduces the last axis (frames), optionally with frame weights of
# shape (replicates, frames), then giving (..., replicates).
FrameMetric = Callable[..., np.ndarray]
MAX_EXACT = 2**16  # enumerate at most this many permutations / sign flips; sample beyond
FAR_Z = 3.5  # Iglewicz & Hoaglin's modified z-score beyond which a seed is reported as far
UNIT = "training seeds"


def frame_mean(values: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Mean over the last axis (frames); with weights (replicates, frames): (..., replicates)."""
    if weights is None:
        return values.mean(axis=-1)
    return values @ weights.T / weights.sum(axis=-1)


def rmse(squared_errors: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    return np.sqrt(frame_mean(squared_errors, weights))


def mean(values: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    return frame_mean(values, weights)


# --- the verdict: a test on one value per training seed -------------------------------------


@dataclass(frozen=True)
class SeedTest:
    """Procedure claim, unit = training seed: a − b of the seed means, its t interval at `level`
    (Welch–Satterthwaite df, or n − 1 when paired) and the two-sided p-value of `test`. p and the
    interval are nan where no test is possible; `notes` says why, and names far seeds."""

    test: str  # "Welch t", "exact permutation", "paired t", "exact sign-flip"
    estimate: float
    low: float
    high: float
    p_value: float
    level: float
    n_a: int
    n_b: int
    df: float
    smallest_p: float  # the least p `test` can give at these n (0 for a t test)
    paired: bool
    notes: tuple[str, ...] = ()

    @property
    def n(self) -> str:
        """The sample size with its unit, e.g. "n = 3 + 3 training seeds"."""
        if self.paired:
            return f"n = {self.n_a} paired {UNIT}"
        return f"n = {self.n_a} + {self.n_b} {UNIT}"

    @property
    def label(self) -> str:
        return f"{self.test} on seed means, {self.n}"


def welch_arrays(a: np.ndarray, b: np.ndarray, level: float = 0.95) -> tuple[np.ndarray, ...]:
    """Welch's t over the last axis (seeds) of a and b: (estimate, low, high, p, df). nan where
    both arms have zero variance (no t statistic)."""
    na, nb = a.shape[-1], b.shape[-1]
    va, vb = a.var(axis=-1, ddof=1) / na, b.var(axis=-1, ddof=1) / nb
    d = a.mean(axis=-1) - b.mean(axis=-1)
    se = np.sqrt(va + vb)
    with np.errstate(divide="ignore", invalid="ignore"):
        df = (va + vb) ** 2 / (va**2 / (na - 1) + vb**2 / (nb - 1))
        t = d / se
    ok = se > _tolerance(a, b)
    df, t = np.where(ok, df, np.nan), np.where(ok, t, np.nan)
    p = 2.0 * stats.t.sf(np.abs(t), df)
    half = stats.t.ppf(0.5 + level / 2, df) * se
    return d, d - half, d + half, p, df


def paired_arrays(a: np.ndarray, b: np.ndarray, level: float = 0.95) -> tuple[np.ndarray, ...]:
    """Paired t over the last axis (seed pairs): (estimate, low, high, p, df); nan where the
    differences have zero variance."""
    d = a - b
    n = d.shape[-1]
    estimate = d.mean(axis=-1)
    se = d.std(axis=-1, ddof=1) / math.sqrt(n)
    ok = se > _tolerance(a, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ok, estimate / se, np.nan)
    df = np.full_like(estimate, n - 1.0)
    p = 2.0 * stats.t.sf(np.abs(t), df)
    half = np.where(ok, stats.t.ppf(0.5 + level / 2, df) * se, np.nan)
    return estimate, estimate - half, estimate + half, p, df


def _tolerance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A standard error below this is rounding, not seed spread (e.g. a − (a − 0.05))."""
    scale = np.maximum(np.abs(a).max(axis=-1), np.abs(b).max(axis=-1))
    return 1e-12 * np.maximum(1.0, scale)


def sign_flip_p(d: np.ndarray, n_resamples: int = 9999, seed: int = 0) -> np.ndarray:
    """Exact two-sided sign-flip p of "mean(d) = 0" over the last axis (paired differences):
    2 · min(P(T ≤ t), P(T ≥ t)) over all 2^n sign flips (scipy.stats.permutation_test's
    definition), or over `n_resamples` random flips when 2^n > MAX_EXACT."""
    n = d.shape[-1]
    signs = _signs(n, n_resamples, seed)
    return _two_sided(d.mean(axis=-1), d @ signs.T / n, exact=2**n <= MAX_EXACT)


@functools.cache
def _signs(n: int, n_resamples: int, seed: int) -> np.ndarray:
    if 2**n <= MAX_EXACT:
        return 1.0 - 2.0 * np.array(list(itertools.product((0, 1), repeat=n)))
    return np.random.default_rng(seed).choice((-1.0, 1.0), size=(n_resamples, n))


def permutation_p(
    a: np.ndarray, b: np.ndarray, n_resamples: int = 9999, seed: int = 0
) -> np.ndarray:
    """Exact two-sided permutation p of "a and b are exchangeable" for the difference of means
    over the last axis (independent seeds), over all C(n_a + n_b, n_a) splits, or over
    `n_resamples` random ones when there are more than MAX_EXACT."""
    na, nb = a.shape[-1], b.shape[-1]
    pooled = np.concatenate([a, b], axis=-1)
    splits = _splits(na, nb, n_resamples, seed)
    null = pooled @ splits.T / na - pooled @ (1.0 - splits).T / nb
    exact = math.comb(na + nb, na) <= MAX_EXACT
    return _two_sided(a.mean(axis=-1) - b.mean(axis=-1), null, exact)


@functools.cache
def _splits(na: int, nb: int, n_resamples: int, seed: int) -> np.ndarray:
    """(splits, n_a + n_b) indicators of the seeds that go to a."""
    if math.comb(na + nb, na) <= MAX_EXACT:
        splits = np.zeros((math.comb(na + nb, na), na + nb))
        for row, chosen in enumerate(itertools.combinations(range(na + nb), na)):
            splits[row, list(chosen)] = 1.0
        return splits
    rng = np.random.default_rng(seed)
    order = rng.permuted(np.tile(np.arange(na + nb), (n_resamples, 1)), axis=1)
    return (order < na).astype(float)


def _two_sided(observed: np.ndarray, null: np.ndarray, exact: bool) -> np.ndarray:
    # Ties: success rates tie often, and a split's mean computed by a product differs from the
    # observed mean in the last bits (scipy's tolerance, 100 eps · |observed|, misses them at 0).
    scale = np.maximum(1.0, np.abs(null).max(axis=-1, keepdims=True))
    gamma = np.maximum(np.abs(observed * np.finfo(float).eps * 100)[..., None], 1e-10 * scale)
    low = (null <= observed[..., None] + gamma).sum(axis=-1)
    high = (null >= observed[..., None] - gamma).sum(axis=-1)
    if exact:
        count = null.shape[-1]
        return np.minimum(1.0, 2.0 * np.minimum(low, high) / count)
    count = null.shape[-1] + 1  # the observed split counts once (scipy's randomised p)
    return np.minimum(1.0, 2.0 * (np.minimum(low, high) + 1) / count)


def smallest_p(test: str, n_a: int, n_b: int | None = None) -> float:
    """The least two-sided p that `test` can give: 2 / 2^n for an exact sign-flip over n pairs,
    2 / C(n_a + n_b, n_a) for an exact permutation over independent seeds, 0 for a t test."""
    if test == "exact sign-flip":
        return min(1.0, 2.0 / 2.0**n_a)
    if test == "exact permutation":
        return min(1.0, 2.0 / math.comb(n_a + (n_a if n_b is None else n_b), n_a))
    return 0.0


def independent_seeds(a, b, level: float = 0.95, test: str = "welch") -> SeedTest:
    """Procedure claim, independent training seeds (no shared checkpoint or stage I): a − b of
    the seed means. test="welch": Welch's t (the default verdict); test="permutation": the exact
    permutation test over seeds, with the Welch interval. Both arms with zero seed variance:
    the exact permutation p and no interval. Fewer than 2 seeds in an arm: no test."""
    if test not in ("welch", "permutation"):
        raise ValueError(f"test={test!r}: expected 'welch' or 'permutation'")
    a, b = _seed_values(a, "a"), _seed_values(b, "b")
    notes = _far_notes(a, "a") + _far_notes(b, "b")
    name = "Welch t" if test == "welch" else "exact permutation"
    if min(len(a), len(b)) < 2:
        notes += (f"fewer than 2 {UNIT} in an arm: no test",)
        return _untested(name, a, b, level, False, notes)
    d, low, high, p, df = (float(x) for x in welch_arrays(a, b, level))
    if math.isnan(df):  # zero variance in both arms
        name, low, high = "exact permutation", math.nan, math.nan
        notes += ("zero seed variance in both arms: no t interval; the exact permutation p",)
    if name == "exact permutation":
        p = float(permutation_p(a, b))
    least = smallest_p(name, len(a), len(b))
    return SeedTest(name, d, low, high, p, level, len(a), len(b), df, least, False, notes)


def paired_seeds(a, b, level: float = 0.95, test: str = "t") -> SeedTest:
    """Procedure claim, seeds paired (the arms share a checkpoint or a stage I; a[i] and b[i] come
    from training seed i): mean of a − b. test="t": the paired t (the default verdict);
    test="sign-flip": the exact sign-flip test, with the paired t interval. Zero variance of the
    differences: the sign-flip p and no interval. Fewer than 2 pairs: no test."""
    if test not in ("t", "sign-flip"):
        raise ValueError(f"test={test!r}: expected 't' or 'sign-flip'")
    a, b = _seed_values(a, "a"), _seed_values(b, "b")
    if len(a) != len(b):
        raise ValueError(f"paired seeds: a has {len(a)} seeds, b {len(b)}")
    notes = _far_notes(a - b, "a − b")
    name = "paired t" if test == "t" else "exact sign-flip"
    if len(a) < 2:
        notes += (f"fewer than 2 paired {UNIT}: no test",)
        return _untested(name, a, b, level, True, notes)
    d, low, high, p, df = (float(x) for x in paired_arrays(a, b, level))
    if math.isnan(low):  # zero variance of the differences
        name = "exact sign-flip"
        notes += ("zero variance of the paired differences: no t interval; the sign-flip p",)
    if name == "exact sign-flip":
        p = float(sign_flip_p(a - b))
    least = smallest_p(name, len(a))
    return SeedTest(name, d, low, high, p, level, len(a), len(b), df, least, True, notes)


def _seed_values(values, name: str) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or len(x) == 0 or not np.all(np.isfinite(x)):
        raise ValueError(f"{name}: expected one finite value per training seed, got {x!r}")
    return x


def _untested(name, a, b, level, paired, notes) -> SeedTest:
    d = float(np.mean(a - b) if paired else a.mean() - b.mean())
    nan = math.nan
    return SeedTest(name, d, nan, nan, nan, level, len(a), len(b), nan, nan, paired, notes)


def far_seeds(values) -> np.ndarray:
    """Indices of the seeds whose modified z-score 0.6745 · |x − median| / MAD exceeds 3.5
    (Iglewicz & Hoaglin), e.g. a seed that did not learn; where MAD = 0 (ties, as success rates
    give), |x − median| / (1.2533 · mean absolute deviation) instead. Reported, never dropped:
    the verdict keeps every seed."""
    x = np.asarray(values, dtype=float)
    if len(x) < 3:
        return np.array([], dtype=int)
    off = np.abs(x - np.median(x))
    mad, mean_ad = np.median(off), off.mean()
    if mad > 0:
        return np.flatnonzero(0.6745 * off / mad > FAR_Z)
    if mean_ad > 0:
        return np.flatnonzero(off / (1.2533 * mean_ad) > FAR_Z)
    return np.array([], dtype=int)


def _far_notes(values: np.ndarray, name: str) -> tuple[str, ...]:
    far = far_seeds(values)
    if len(far) == 0:
        return ()
    shown = ", ".join(f"#{i} ({values[i]:.3g})" for i in far)
    return (f"{name}: {len(far)} of {len(values)} seeds far from the others: {shown}",)


# --- a secondary view: the hierarchical bootstrap -------------------------------------------


@dataclass(frozen=True)
class BootstrapView:
    """Procedure claim, secondary view (not a verdict): the percentile interval of a − b of the
    seed-mean metric, resampling each arm's training seeds and, shared by both arms, the test
    trajectories (clusters of frames)."""

    estimate: float
    low: float
    high: float
    level: float
    n_a: int
    n_b: int
    clusters: int

    @property
    def label(self) -> str:
        return (
            f"hierarchical bootstrap ({self.n_a} + {self.n_b} {UNIT}, then {self.clusters} "
            "test trajectories): a view, not a verdict"
        )


def hierarchical_bootstrap(
    a: np.ndarray,
    b: np.ndarray,
    clusters: np.ndarray,
    metric: FrameMetric = mean,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> BootstrapView:
    """See BootstrapView. a, b: (seeds, frames) per-frame values on the same frames; clusters:
    (frames,) the trajectory of each frame. Each replicate draws the trajectories with
    replacement (the same draw for both arms), then each arm's seeds with replacement."""
    a, b, clusters = np.asarray(a, float), np.asarray(b, float), np.asarray(clusters)
    if a.ndim != 2 or b.ndim != 2 or not a.shape[1] == b.shape[1] == len(clusters) > 0:
        raise ValueError(
            f"expected (seeds, frames) arrays on the same frames and one cluster per frame, "
            f"got {a.shape}, {b.shape}, {clusters.shape}"
        )
    rng = np.random.default_rng(seed)
    _, member = np.unique(clusters, return_inverse=True)
    k = member.max() + 1
    draws = rng.integers(0, k, size=(n_boot, k))
    counts = (draws[:, :, None] == np.arange(k)).sum(axis=1)  # (n_boot, k) draws per trajectory
    weights = counts[:, member].astype(float)  # (n_boot, frames)

    def seed_mean(values: np.ndarray) -> np.ndarray:
        per_seed = metric(values, weights)  # (seeds, n_boot)
        drawn = rng.integers(0, len(values), size=(n_boot, len(values)))
        return per_seed[drawn, np.arange(n_boot)[:, None]].mean(axis=1)

    replicates = seed_mean(a) - seed_mean(b)
    low, high = np.quantile(replicates, [(1 - level) / 2, (1 + level) / 2])
    estimate = float(metric(a).mean() - metric(b).mean())
    return BootstrapView(estimate, float(low), float(high), level, len(a), len(b), int(k))


@dataclass(frozen=True)
class FrameComparison:
    """Procedure claim from per-frame test values: the verdict on the seed values, and the
    hierarchical bootstrap view (None without trajectories)."""

    verdict: SeedTest
    view: BootstrapView | None


def compare_frames(
    a: np.ndarray,
    b: np.ndarray,
    metric: FrameMetric = mean,
    clusters: np.ndarray | None = None,
    paired: bool = False,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> FrameComparison:
    """Procedure claim, system vs system offline: a, b (seeds, frames) on the same test frames.
    The verdict tests metric(a) against metric(b), one value per training seed (Welch; paired t
    when the arms share a checkpoint or a stage I); with `clusters` (the trajectory of each
    frame), the hierarchical bootstrap besides."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1] or a.shape[1] == 0:
        raise ValueError(
            f"expected (seeds, frames) arrays on the same frames, got {a.shape}, {b.shape}"
        )
    test = paired_seeds if paired else independent_seeds
    verdict = test(metric(a), metric(b), level)
    view = None
    if clusters is not None:
        view = hierarchical_bootstrap(a, b, clusters, metric, n_boot, level, seed)
    return FrameComparison(verdict, view)


# --- power, stated up front ------------------------------------------------------------------


@dataclass(frozen=True)
class Power:
    """What a procedure comparison with n training seeds per arm can show: the minimal detectable
    difference of seed means (two-sided t at `alpha`, `power`), and the least p of the exact
    test against the least Holm-adjusted p needed over k comparisons."""

    n: int
    sd: float
    paired: bool
    alpha: float
    power: float
    k: int
    mdd: float
    exact_test: str
    exact_smallest_p: float

    @property
    def exact_can_reject(self) -> bool:
        """Whether the exact test could reject even its most extreme outcome after Holm over k:
        the smallest adjusted p is k · the smallest p."""
        return self.k * self.exact_smallest_p <= self.alpha

    @property
    def sentence(self) -> str:
        design = "paired" if self.paired else "per arm"
        text = (
            f"at {self.n} {UNIT} {design} (seed sd {self.sd:.3g}) the minimal detectable "
            f"difference is {self.mdd:.3g} (α {self.alpha:g}, {self.power:.0%} power)"
        )
        least = f"{self.exact_smallest_p:.3g}"
        if not self.exact_can_reject:
            return (
                f"{text}; an {self.exact_test} test cannot reject anything with Holm over "
                f"{self.k} comparison{'s' * (self.k != 1)} (least p {least} · {self.k} > "
                f"{self.alpha:g})"
            )
        return f"{text}; an {self.exact_test} test can reach p {least}"


def minimal_detectable_difference(
    n: int, sd: float, paired: bool = False, alpha: float = 0.05, power: float = 0.8
) -> float:
    """Procedure claim: the least true difference of seed means that the verdict detects with
    `power` at two-sided `alpha`: Welch's t on independent arms of n training seeds each with
    seed sd `sd` (welch_power), or the paired t on n pairs with `sd` the sd of the paired
    differences (noncentral t, df n − 1). inf below 2 seeds."""
    if n < 2:
        return math.inf
    if paired:
        effect = TTestPower().solve_power(nobs=n, alpha=alpha, power=power)
    else:
        # the pooled t's effect (df 2n − 2) is a lower bound: Welch's df is at most 2n − 2
        low = TTestIndPower().solve_power(nobs1=n, ratio=1.0, alpha=alpha, power=power)
        high = 1.5 * low
        while welch_power(high, n, alpha) < power:
            low, high = high, 1.5 * high
        effect = optimize.brentq(lambda e: welch_power(e, n, alpha) - power, low, high)
    return float(effect) * sd


def welch_power(effect: float, n: int, alpha: float = 0.05) -> float:
    """Power of the two-sided Welch test with n seeds per arm, equal seed sd, at a true difference
    of `effect` sds. With equal n the Welch statistic is the pooled t (noncentral t, df 2n − 2,
    noncentrality effect · √(n/2)), and its df depends only on B = s_a² / (s_a² + s_b²) ~
    Beta((n−1)/2, (n−1)/2), independent of the statistic: df = (n − 1) / (B² + (1 − B)²). The
    power is the mean over B (400 equal-probability nodes) of the noncentral t's tail beyond
    the critical value at that df."""
    b = stats.beta.ppf((np.arange(400) + 0.5) / 400, (n - 1) / 2, (n - 1) / 2)
    df = (n - 1) / (b**2 + (1 - b) ** 2)
    crit = stats.t.ppf(1 - alpha / 2, df)
    nc, df_t = effect * math.sqrt(n / 2), 2 * n - 2
    upper, lower = stats.nct.sf(crit, df_t, nc), stats.nct.sf(crit, df_t, -nc)  # P(T < −crit)
    return float(np.mean(upper + np.nan_to_num(lower)))  # lower: nan where it underflows


def seed_power(
    n: int, sd: float, paired: bool = False, k: int = 1, alpha: float = 0.05, power: float = 0.8
) -> Power:
    """See Power: n training seeds per arm (or n pairs), k comparisons in the Holm family."""
    mdd = minimal_detectable_difference(n, sd, paired, alpha, power)
    exact = "exact sign-flip" if paired else "exact permutation"
    return Power(n, sd, paired, alpha, power, k, mdd, exact, smallest_p(exact, n, n))


def holm(p_values: np.ndarray | list[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (family-wise error rate), in the input order: the k-th
    smallest of m is multiplied by m − k + 1, then made non-decreasing and capped at 1 (as
    statsmodels' multipletests(method="holm"), which calls gc.collect() on every call: 0.6 s
    in a process that has torch loaded). nan p-values (no test) stay nan and are not counted."""
    p = np.asarray(p_values, dtype=float)
    adjusted = np.full(p.shape, np.nan)
    tested = np.flatnonzero(~np.isnan(p))
    m = len(tested)
    order = tested[np.argsort(p[tested], kind="stable")]
    scaled = np.minimum(1.0, p[order] * (m - np.arange(m)))
    adjusted[order] = np.maximum.accumulate(scaled)
    return adjusted


# --- the old procedure, kept for its callers until they move --------------------------------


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
    """The old procedure, not a verdict: it resamples seeds and test frames i.i.d., so at 3 seeds
    its p < 0.05 rejects a true null in 15–21 % of cases (tests/compare). Use compare_frames.

    a, b: (seeds, frames) per-frame values on the same frames. Each replicate draws the frames
    once (shared) and each system's seeds with replacement. Percentile interval;
    p = 2 · min(P*(d ≤ 0), P*(d ≥ 0)), at least 1 / n_boot.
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
