"""Fixed-target runtimes and ERT (COCO, IOHprofiler): evaluations to each target, the expected
running time with its bootstrap interval, success rates, the runtime ECDF's area. Pure functions
of arrays, each checked against a hand computation or the library it wraps (docs/report.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

CONFIDENCE = 0.95
RESAMPLES = 2000


def runtimes(fitness: Sequence[float], targets: Sequence[float], budget: int | None = None):
    """Per target, evaluations until the best so far first reached it (1-based); ∞ if it did not
    within the first ``budget`` evaluations. Cached duplicates are evaluations, as in COCO."""
    f = np.asarray(fitness, dtype=float)[:budget]
    best = np.maximum.accumulate(np.where(np.isnan(f), -np.inf, f)) if f.size else f
    index = np.searchsorted(best, np.asarray(targets, dtype=float), side="left")
    return np.where(index < f.size, index + 1.0, np.inf)


def ert(runtimes: Sequence[float], spent: Sequence[float]) -> float:
    """Expected running time: evaluations spent over all runs (a run's runtime if it reached the
    target, else all it spent) divided by the number of successes; ∞ with no success."""
    rt, spent = np.asarray(runtimes, dtype=float), np.asarray(spent, dtype=float)
    solved = np.isfinite(rt)
    if not solved.any():
        return math.inf
    return float(np.where(solved, rt, spent).sum() / solved.sum())


def _success_per_evaluation(rt: np.ndarray, spent: np.ndarray, axis: int = -1) -> np.ndarray:
    """1 / ERT, which stays finite (0) for a resample without a success."""
    solved = np.isfinite(rt)
    return solved.sum(axis=axis) / np.where(solved, rt, spent).sum(axis=axis)


def _bootstrap(data: tuple, statistic, seed: int) -> tuple[float, float]:
    from scipy import stats

    result = stats.bootstrap(
        data,
        statistic,
        paired=True,
        vectorized=True,
        method="percentile",
        confidence_level=CONFIDENCE,
        n_resamples=RESAMPLES,
        rng=np.random.default_rng(seed),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def ert_interval(runtimes: Sequence[float], spent: Sequence[float], seed: int = 0):
    """Percentile bootstrap CI of ERT, resampling runs (runtime and evaluations spent together).

    The bootstrap runs on 1/ERT (successes per evaluation), which is 0 for a resample with no
    success; the percentile interval is invariant under that monotone map, so the ERT bounds are
    the reciprocals and such resamples count as ERT = ∞ instead of being dropped (dropping them
    would shift the interval towards the lucky resamples). The upper bound is ∞ once more than
    2.5 % of resamples have no success. Fewer than two runs: (NaN, NaN).
    """
    rt, spent = np.asarray(runtimes, dtype=float), np.asarray(spent, dtype=float)
    if rt.size < 2:
        return math.nan, math.nan
    low, high = _bootstrap((rt, spent), _success_per_evaluation, seed)
    return (1 / high if high > 0 else math.inf), (1 / low if low > 0 else math.inf)


def success_interval(runtimes: Sequence[float]) -> tuple[float, float]:
    """Clopper–Pearson (exact) 95 % interval of the success rate (scipy's ``binomtest``): a
    bootstrap of 15 successes in 15 would give the impossible [1, 1]."""
    from scipy import stats

    solved = np.isfinite(np.asarray(runtimes, dtype=float))
    if solved.size == 0:
        return math.nan, math.nan
    interval = stats.binomtest(int(solved.sum()), solved.size).proportion_ci(
        confidence_level=CONFIDENCE, method="exact"
    )
    return float(interval.low), float(interval.high)


@dataclass
class TargetResult:
    """One optimiser on one (problem, target): successes, ERT and their bootstrap CIs."""

    problem: str
    optimizer: str
    target: float
    runs: int
    successes: int
    ert: float
    ert_low: float
    ert_high: float
    rate_low: float
    rate_high: float

    @property
    def rate(self) -> float:
        return self.successes / self.runs if self.runs else math.nan


def target_results(
    problem: str, optimizer: str, targets: Sequence[float], rt: np.ndarray, spent: np.ndarray
) -> list[TargetResult]:
    """ERT and success rate per target from a runs x targets runtime matrix."""
    rt = np.asarray(rt, dtype=float).reshape(len(spent), len(targets))
    results = []
    for column, target in enumerate(targets):
        runtimes_t = rt[:, column]
        ert_low, ert_high = ert_interval(runtimes_t, spent)
        rate_low, rate_high = success_interval(runtimes_t)
        results.append(
            TargetResult(
                problem,
                optimizer,
                float(target),
                runs=len(spent),
                successes=int(np.isfinite(runtimes_t).sum()),
                ert=ert(runtimes_t, spent),
                ert_low=ert_low,
                ert_high=ert_high,
                rate_low=rate_low,
                rate_high=rate_high,
            )
        )
    return results


def ecdf_area(runtimes: Sequence[float], budget: float) -> float:
    """Area under the runtime ECDF on a log evaluations axis from 1 to ``budget``, normalised to
    [0, 1]: a (problem, target, seed) triple solved after r evaluations adds
    (log B − log r) / log B, an unsolved one nothing. An anytime score (1 = all at once)."""
    rt = np.asarray(runtimes, dtype=float)
    if rt.size == 0 or budget <= 1:
        return math.nan
    solved = rt[np.isfinite(rt) & (rt <= budget)]
    return float(np.sum(1 - np.log(solved) / math.log(budget)) / rt.size)


def censored(runtimes: Sequence[float], budget: int) -> np.ndarray:
    """Runtimes with every unsolved run at budget + 1: tied with each other, above every solved
    run, so a rank test orders them last without inventing a runtime."""
    rt = np.asarray(runtimes, dtype=float)
    return np.where(np.isfinite(rt), rt, budget + 1.0)
