"""What a design of n seeds can detect with the Wilcoxon signed-rank test: its smallest
attainable p, its power against a normal shift or against resampled observed differences, and
the seeds that power needs. Pure functions of arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitbench.analysis.significance import ZERO_METHOD

POWER = 0.8
PERCENT_POWER = f"{POWER * 100:g} %"
#: Asymptotic relative efficiency of the signed-rank test to the paired t test under normality.
ARE_WILCOXON = 3 / math.pi


def min_attainable_p(n: int) -> float:
    """The smallest two-sided exact Wilcoxon p with n untied pairs: 2 / 2^n."""
    return 2.0 / 2**n if n > 0 else 1.0


def wilcoxon_power(
    d_z: float, n: int, alpha: float, simulations: int = 2000, seed: int = 0
) -> float:
    """Share of simulated designs (n paired differences ~ Normal(d_z, 1)) in which the two-sided
    Wilcoxon test (scipy, exact for n ≤ 50) has p < α."""
    from scipy import stats

    if n < 1:
        return 0.0
    d = np.random.default_rng(seed).normal(d_z, 1.0, size=(simulations, n))
    return float((stats.wilcoxon(d, axis=1).pvalue < alpha).mean())


def detectable_effect(n: int, alpha: float, power: float = POWER, simulations: int = 2000):
    """The smallest d_z the Wilcoxon test detects with ``power`` at ``alpha`` with n seeds, by
    simulation and bisection (to 0.01); ∞ if even 2 / 2^n is not below α."""
    if min_attainable_p(n) >= alpha or wilcoxon_power(20.0, n, alpha, simulations) < power:
        return math.inf
    low, high = 0.0, 20.0
    while high - low > 0.01:
        middle = (low + high) / 2
        if wilcoxon_power(middle, n, alpha, simulations) >= power:
            high = middle
        else:
            low = middle
    return high


def seeds_needed(d_z: float, alpha: float, power: float = POWER, limit: int = 100_000) -> float:
    """Seeds for ``power`` against effect d_z: the paired t test's n (noncentral t, two-sided)
    divided by the Wilcoxon test's ARE 3/π, and at least the n whose 2 / 2^n is below α."""
    from scipy import stats

    if math.isnan(d_z) or d_z == 0:
        return math.inf
    if math.isinf(d_z):
        n_t = 2.0
    else:
        n = np.arange(2, limit + 1)
        critical = stats.t.ppf(1 - alpha / 2, n - 1)
        shift = abs(d_z) * np.sqrt(n)
        reach = stats.nct.sf(critical, n - 1, shift) + stats.nct.cdf(-critical, n - 1, shift)
        # scipy's noncentral t gives NaN far in its tail (large shifts): there the normal
        # approximation of the power is exact to many digits
        reach = np.where(np.isnan(reach), stats.norm.sf(critical - shift), reach)
        enough = np.flatnonzero(reach >= power)
        if not enough.size:
            return math.inf
        n_t = float(n[enough[0]])
    floor = math.ceil(math.log2(2 / alpha) + 1e-12)
    return float(max(math.ceil(n_t / ARE_WILCOXON), floor))


# --- power of the test that runs: resampled observed differences ----------------------------


#: Above this many seeds the power simulation uses the signed-rank test's normal approximation
#: (scipy's own switch from its exact table).
EXACT_LIMIT = 50


def signed_rank_p(differences: Sequence[float]) -> float:
    """Two-sided exact p of the Wilcoxon signed-rank test with midranks for tied |d| and zeros
    split half and half (:data:`ZERO_METHOD`): the distribution of T+ over all 2ⁿ sign flips of
    the non-zero differences, counted by convolution on doubled ranks.

    The same p as ``scipy.stats.wilcoxon(d, zero_method="zsplit",
    method=PermutationMethod())`` enumerating every pattern, which is too slow to repeat for
    thousands of simulated designs; scipy's exact table assumes no ties, which resampled
    differences always have."""
    from scipy import stats

    d = np.asarray(differences, dtype=float)
    doubled = np.rint(2 * stats.rankdata(np.abs(d))).astype(int)[d != 0]
    if doubled.size == 0:
        return 1.0
    counts = np.zeros(int(doubled.sum()) + 1)
    counts[0] = 1.0
    for rank in doubled:
        counts[rank:] = counts[rank:] + counts[:-rank].copy()
    counts /= counts.sum()
    observed = int(doubled[d[d != 0] > 0].sum())
    upper, lower = counts[observed:].sum(), counts[: observed + 1].sum()
    return float(min(1.0, 2 * min(upper, lower)))


def _resampled_p(samples: np.ndarray) -> np.ndarray:
    """The two-sided signed-rank p of each row: exact up to :data:`EXACT_LIMIT` seeds."""
    from scipy import stats

    if samples.shape[1] > EXACT_LIMIT:
        return stats.wilcoxon(samples, zero_method=ZERO_METHOD, method="approx", axis=1).pvalue
    return np.array([signed_rank_p(row) for row in samples])


def resampled_power(
    differences: Sequence[float], n: int, alpha: float, simulations: int = 1000, seed: int = 0
) -> float:
    """Power of the Wilcoxon signed-rank test against differences like the observed ones: the
    share of ``simulations`` designs of n seeds, each drawn from the observed paired differences
    with replacement, in which the two-sided test has p < α. Unlike a normal shift with d_z
    it keeps their skew and their bounds."""
    d = np.asarray(differences, dtype=float)
    d = d[np.isfinite(d)]
    if d.size == 0 or n < 1 or not np.any(d):
        return 0.0
    samples = np.random.default_rng(seed).choice(d, size=(simulations, n), replace=True)
    return float((_resampled_p(samples) < alpha).mean())


def seeds_for_power(
    differences: Sequence[float],
    alpha: float,
    power: float = POWER,
    limit: int = 400,
    simulations: int = 400,
) -> float:
    """The fewest seeds at which :func:`resampled_power` reaches ``power`` (doubling, then
    bisection); ∞ if not within ``limit`` seeds."""
    start = max(2, math.ceil(math.log2(2 / alpha) + 1e-12))
    if resampled_power(differences, limit, alpha, simulations) < power:
        return math.inf
    high = start
    while resampled_power(differences, high, alpha, simulations) < power:
        high = min(2 * high, limit)
    low = max(start, high // 2)
    while low < high:
        middle = (low + high) // 2
        if resampled_power(differences, middle, alpha, simulations) >= power:
            high = middle
        else:
            low = middle + 1
    return float(high)


@dataclass
class PairPower:
    """What the design could detect for one pair: the power of its test against differences
    like the observed ones, at the family's planning level α/m."""

    problem: str
    a: str
    b: str
    n: int
    level: float
    power: float
    #: Seeds for :data:`POWER` at the observed differences; NaN when not computed (a detected
    #: pair needs none).
    seeds: float = math.nan
