"""The report's descriptive statistics and effect sizes, on plain arrays: the paper's Eq. 4
interval, quartiles, bootstrap intervals of shares, ECDFs, Vargha–Delaney A, rank-biserial r,
d_z and Holm's correction, with the per-run series they are computed on.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gaitbench.analysis.paper import THRESHOLD

ALPHA = 0.05


def confidence_interval(values: Sequence[float], alpha: float = ALPHA) -> tuple[float, float]:
    """Mean and half-width of the paper's Eq. 4 interval: ``X ± q · σ/√n``.

    ``q`` is Student's t quantile ``t(1 - α/2, n - 1)`` for n < 30 and the normal quantile
    ``z(1 - α/2)`` otherwise, exactly as Eq. 4 switches; σ is the sample standard deviation
    (ddof = 1). With fewer than two values there is no spread to estimate: the half-width is NaN.
    """
    from scipy import stats

    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = x.size
    if n == 0:
        return math.nan, math.nan
    mean = float(x.mean())
    if n < 2:
        return mean, math.nan
    quantile = stats.t.ppf(1 - alpha / 2, n - 1) if n < 30 else stats.norm.ppf(1 - alpha / 2)
    return mean, float(quantile * x.std(ddof=1) / math.sqrt(n))


def curve_interval(matrix: np.ndarray, alpha: float = ALPHA) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 4 column by column: rows are repetitions, columns generations (or evaluations)."""
    pairs = [confidence_interval(column, alpha) for column in np.asarray(matrix, float).T]
    if not pairs:
        return np.zeros(0), np.zeros(0)
    mean, half = zip(*pairs, strict=True)
    return np.array(mean), np.array(half)


def median_iqr(values: Sequence[float]) -> tuple[float, float, float]:
    """Median, first and third quartile: robust companions to Eq. 4's mean for skewed runs."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    q1, median, q3 = np.percentile(x, [25, 50, 75])
    return float(median), float(q1), float(q3)


def first_generation_reaching(
    mean_curve: Sequence[float], threshold: float = THRESHOLD
) -> int | None:
    """The first generation (1-based) whose value is at least ``threshold``; None if never."""
    for generation, value in enumerate(mean_curve, start=1):
        if np.isfinite(value) and value >= threshold:
            return generation
    return None


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (statsmodels), in the input order; NaN is left out of
    the family and stays NaN. Rejecting where the adjusted value is below α controls the
    family-wise error rate."""
    from statsmodels.stats.multitest import multipletests

    p = np.asarray(pvalues, dtype=float)
    adjusted = np.full(p.shape, math.nan)
    valid = np.isfinite(p)
    if valid.any():
        adjusted[valid] = multipletests(p[valid], method="holm")[1]
    return adjusted


def vargha_delaney_a(a: Sequence[float], b: Sequence[float]) -> float:
    """Vargha–Delaney A = U / (n m) (scipy's Mann–Whitney U): P(A > B) + ½ P(A = B) over all
    pairs, ignoring any pairing; 0.5 is no effect, 1.0 means A always wins. NaN in either
    sample gives NaN, as does an empty one."""
    from scipy import stats

    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.size == 0 or y.size == 0:
        return math.nan
    return float(stats.mannwhitneyu(x, y).statistic / (x.size * y.size))


def quartiles(traces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Q1, median, Q3 over rows (seeds) per column (evaluations) of best-so-far traces."""
    q1, median, q3 = np.nanpercentile(np.asarray(traces, dtype=float), [25, 50, 75], axis=0)
    return q1, median, q3


def rank_biserial(a: Sequence[float], b: Sequence[float]) -> float:
    """Matched-pairs rank-biserial correlation (Kerby 2014): (T+ − T−) / (T+ + T−) of the signed
    ranks of a − b, zero differences split half and half (as the Wilcoxon tests' ZERO_METHOD);
    +1: A always better."""
    from scipy import stats

    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    if d.size == 0:
        return math.nan
    ranks = stats.rankdata(np.abs(d))
    return float((ranks[d > 0].sum() - ranks[d < 0].sum()) / ranks.sum())


def cohen_dz(a: Sequence[float], b: Sequence[float]) -> float:
    """Mean over standard deviation (ddof = 1) of the paired differences: the effect in power
    planning. ±∞ when every difference is the same non-zero value, NaN when all are 0."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    if d.size < 2:
        return math.nan
    sd = d.std(ddof=1)
    if sd == 0:
        return math.copysign(math.inf, d.mean()) if d.mean() else math.nan
    return float(d.mean() / sd)


def share_interval(values: Sequence[float], seed: int = 0) -> tuple[float, float, float]:
    """Mean of per-seed shares with a 95 % percentile bootstrap interval (scipy, 2000
    resamples), which stays inside [0, 1] as a share must; Eq. 4's mean ± t·σ/√n does not
    (87.5 ± 158.8 % from three seeds). Fewer than two values: no interval (NaN)."""
    from scipy import stats

    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(x.mean())
    if x.size < 2:
        return mean, math.nan, math.nan
    if np.all(x == x[0]):
        return mean, mean, mean
    interval = stats.bootstrap(
        (x,), np.mean, method="percentile", n_resamples=2000, rng=np.random.default_rng(seed)
    ).confidence_interval
    return mean, float(interval.low), float(interval.high)


def ecdf(first_hits: Sequence[float], grid: Sequence[float]) -> np.ndarray:
    """Share of repetitions that had reached the target within each budget of ``grid``."""
    hits = np.asarray(first_hits, dtype=float)
    if hits.size == 0:
        return np.zeros(len(grid))
    return np.array([(hits <= budget).mean() for budget in grid])


def step_values(steps: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A best-so-far series read at ``grid``: the last value logged at or before each point."""
    order = np.argsort(steps)
    steps, values = np.asarray(steps)[order], np.asarray(values)[order]
    index = np.searchsorted(steps, grid, side="right") - 1
    return np.where(index >= 0, values[np.clip(index, 0, None)], math.nan)
