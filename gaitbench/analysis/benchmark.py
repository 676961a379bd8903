"""Fixed-target runtimes, ERT, paired tests over seeds, power and the verdict, on plain arrays.

Nothing here knows about MLflow: every function takes numbers (fitness in evaluation order,
runtimes, a seeds x optimisers table), so each is checked against a hand computation or the
library it wraps. Conventions (COCO, IOHprofiler, Demšar 2006) are in docs/report.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

ALPHA = 0.05
POWER = 0.8
PERCENT_POWER = f"{POWER * 100:g} %"
CONFIDENCE = 0.95
RESAMPLES = 2000
#: Zero differences (both optimisers ended on the same best, as happens when neither improves
#: on the shared initial population) count half for each side: all n seeds stay in the test
#: and a tie is evidence of no difference. The rank-biserial r uses the same convention.
ZERO_METHOD = "zsplit"
#: Asymptotic relative efficiency of the signed-rank test to the paired t test under normality.
ARE_WILCOXON = 3 / math.pi


# --- runtimes and ERT ----------------------------------------------------------------------------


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


def success_interval(runtimes: Sequence[float], seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap CI of the success rate, resampling runs."""
    solved = np.isfinite(np.asarray(runtimes, dtype=float)).astype(float)
    if solved.size < 2:
        return math.nan, math.nan
    return _bootstrap((solved,), lambda x, axis=-1: x.mean(axis=axis), seed)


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


def quartiles(traces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Q1, median, Q3 over rows (seeds) per column (evaluations) of best-so-far traces."""
    q1, median, q3 = np.nanpercentile(np.asarray(traces, dtype=float), [25, 50, 75], axis=0)
    return q1, median, q3


# --- paired tests over seeds ---------------------------------------------------------------------


def rank_biserial(a: Sequence[float], b: Sequence[float]) -> float:
    """Matched-pairs rank-biserial correlation (Kerby 2014): (T+ − T−) / (T+ + T−) of the signed
    ranks of a − b, zero differences split half and half (ZERO_METHOD); +1: A always better."""
    from scipy import stats

    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    if d.size == 0:
        return math.nan
    ranks = stats.rankdata(np.abs(d))
    return float((ranks[d > 0].sum() - ranks[d < 0].sum()) / ranks.sum())


def vargha_delaney(a: Sequence[float], b: Sequence[float]) -> float:
    """Vargha–Delaney A = U / (n m): P(A > B) + ½ P(A = B), ignoring the pairing."""
    from scipy import stats

    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.size == 0 or y.size == 0:
        return math.nan
    return float(stats.mannwhitneyu(x, y).statistic / (x.size * y.size))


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


@dataclass
class PairedComparison:
    """Two optimisers on one problem, paired by seed, on final best fitness."""

    problem: str
    a: str
    b: str
    n: int
    median_difference: float
    statistic: float
    p: float
    p_holm: float
    a12: float
    rank_biserial: float
    d_z: float

    def significant(self, alpha: float = ALPHA) -> bool:
        return bool(np.isfinite(self.p_holm) and self.p_holm < alpha)


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm-adjusted p-values (statsmodels), NaN left out of the family and kept as NaN."""
    from statsmodels.stats.multitest import multipletests

    p = np.asarray(pvalues, dtype=float)
    adjusted = np.full(p.shape, math.nan)
    valid = np.isfinite(p)
    if valid.any():
        adjusted[valid] = multipletests(p[valid], method="holm")[1]
    return adjusted


def wilcoxon_method(differences: np.ndarray) -> Any:
    """scipy's exact null distribution assumes no zero and no tied |d|; with either, the
    permutation distribution of the signs (all 2ⁿ sign patterns enumerated up to n = 13)."""
    from scipy import stats

    d = np.asarray(differences, dtype=float)
    if np.any(d == 0) or np.unique(np.abs(d)).size < d.size:
        return stats.PermutationMethod(n_resamples=9999, rng=0)
    return "auto"


def paired_tests(problem: str, table: dict[str, Sequence[float]]) -> list[PairedComparison]:
    """Two-sided Wilcoxon signed-rank per pair of optimisers (values aligned by seed), Holm over
    the problem's pairs. All-zero differences give p = NaN (nothing to test)."""
    from scipy import stats

    names = list(table)
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
    raw = []
    for a, b in pairs:
        x, y = np.asarray(table[a], dtype=float), np.asarray(table[b], dtype=float)
        if x.size and np.any(x != y):
            result = stats.wilcoxon(x, y, zero_method=ZERO_METHOD, method=wilcoxon_method(x - y))
            raw.append((float(result.statistic), float(result.pvalue)))
        else:
            raw.append((math.nan, math.nan))
    adjusted = holm([p for _, p in raw])
    return [
        PairedComparison(
            problem,
            a,
            b,
            n=len(table[a]),
            median_difference=float(np.median(np.subtract(table[a], table[b])))
            if len(table[a])
            else math.nan,
            statistic=statistic,
            p=p,
            p_holm=float(p_adj),
            a12=vargha_delaney(table[a], table[b]),
            rank_biserial=rank_biserial(table[a], table[b]),
            d_z=cohen_dz(table[a], table[b]),
        )
        for (a, b), (statistic, p), p_adj in zip(pairs, raw, adjusted, strict=True)
    ]


@dataclass
class FriedmanResult:
    """Friedman over blocks (rows) x optimisers (columns), with Conover's post-hoc test."""

    names: list[str]
    blocks: int
    statistic: float
    p: float
    #: Mean rank per optimiser over blocks, 1 = best (highest fitness).
    mean_ranks: dict[str, float]
    #: Holm-adjusted Conover p-values, optimisers x optimisers (a pandas DataFrame).
    posthoc: Any = field(repr=False)


def friedman(names: Sequence[str], blocks: np.ndarray) -> FriedmanResult | None:
    """Friedman's test (scipy) on a blocks x optimisers table of final best fitness, mean ranks,
    and the Conover–Friedman post-hoc test, Holm-adjusted (scikit-posthocs). None for fewer than
    three optimisers (Friedman needs three; the Wilcoxon tests cover two) or two blocks."""
    import pandas as pd
    import scikit_posthocs as sp
    from scipy import stats

    table = np.asarray(blocks, dtype=float)
    if table.ndim != 2 or table.shape[1] < 3 or table.shape[0] < 2:
        return None
    result = stats.friedmanchisquare(*table.T)
    ranks = stats.rankdata(-table, axis=1).mean(axis=0)
    posthoc = sp.posthoc_conover_friedman(pd.DataFrame(table, columns=list(names)), p_adjust="holm")
    return FriedmanResult(
        names=list(names),
        blocks=table.shape[0],
        statistic=float(result.statistic),
        p=float(result.pvalue),
        mean_ranks=dict(zip(names, map(float, ranks), strict=True)),
        posthoc=posthoc,
    )


# --- power ---------------------------------------------------------------------------------------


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


@dataclass
class PowerResult:
    """What the design of one problem could detect."""

    problem: str
    n: int
    pairs: int
    alpha: float
    min_p: float
    detectable: float
    #: The pair with the largest |d_z| observed, and the seeds 80 % power would need for it.
    largest: PairedComparison | None
    seeds_for_largest: float

    @property
    def alpha_per_pair(self) -> float:
        """Holm's first (strictest) step compares the smallest p with α/m: planning level."""
        return self.alpha / max(self.pairs, 1)


def power_analysis(
    problem: str, n: int, comparisons: Sequence[PairedComparison], alpha: float = ALPHA
) -> PowerResult:
    """Detectable d_z with n seeds at α/m, and seeds needed for the largest observed effect."""
    pairs = len(comparisons)
    level = alpha / max(pairs, 1)
    observed = [c for c in comparisons if not math.isnan(c.d_z)]
    largest = max(observed, key=lambda c: abs(c.d_z), default=None)
    return PowerResult(
        problem=problem,
        n=n,
        pairs=pairs,
        alpha=alpha,
        min_p=min_attainable_p(n),
        detectable=detectable_effect(n, level),
        largest=largest,
        seeds_for_largest=seeds_needed(largest.d_z, level) if largest else math.nan,
    )


# --- the verdict ---------------------------------------------------------------------------------


def _number(value: float, digits: int = 3) -> str:
    if math.isinf(value):
        return "∞"
    return f"{value:.{digits}g}"


def _names(items: Sequence[str]) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _winners(results: Sequence[TargetResult]) -> dict[float, tuple[str, ...]]:
    """Per target, the optimisers with the lowest finite ERT (several when tied)."""
    by_target: dict[float, list[TargetResult]] = {}
    for result in results:
        by_target.setdefault(result.target, []).append(result)
    winners = {}
    for target, rows in sorted(by_target.items()):
        best = min(r.ert for r in rows)
        winners[target] = tuple(
            r.optimizer for r in rows if math.isfinite(best) and math.isclose(r.ert, best)
        )
    return winners


def _ert_sentence(problem: str, results: Sequence[TargetResult]) -> str:
    groups: list[tuple[tuple[str, ...], list[float]]] = []
    for target, names in _winners(results).items():
        if groups and groups[-1][0] == names:
            groups[-1][1].append(target)
        else:
            groups.append((names, [target]))
    parts = []
    for names, targets in groups:
        listed = _names([_number(t) for t in targets])
        plural = "s" if len(targets) > 1 else ""
        if names:
            parts.append(f"**{_names(names)}** at target{plural} {listed}")
        else:
            parts.append(f"no optimiser reached target{plural} {listed}")
    return f"On **{problem}**, lowest ERT: " + "; ".join(parts) + "."


def _pair_text(c: PairedComparison) -> str:
    better, worse = (c.a, c.b) if c.rank_biserial >= 0 else (c.b, c.a)
    return (
        f"{better} > {worse} (p_Holm = {c.p_holm:.3g}, r = {abs(c.rank_biserial):.2f}, "
        f"A = {max(c.a12, 1 - c.a12):.2f})"
    )


def _test_sentence(
    problem: str, comparisons: Sequence[PairedComparison], power: PowerResult | None, alpha: float
) -> str:
    significant = [c for c in comparisons if c.significant(alpha)]
    n = comparisons[0].n if comparisons else 0
    pairs = f"{len(comparisons)} pair" + ("s" if len(comparisons) > 1 else "")
    head = f"Paired Wilcoxon on **{problem}** ({n} seeds, Holm over {pairs}): "
    if significant:
        return head + "; ".join(map(_pair_text, significant)) + "; no other pair differs."
    text = head + f"no pair differs significantly at α = {alpha}"
    if power is None:
        return text + "."
    if math.isinf(power.detectable):
        text += (
            f", and none can: with {power.n} seeds the smallest attainable p is "
            f"{power.min_p:.3g}, not below α/m = {power.alpha_per_pair:.3g}"
        )
    else:
        text += (
            f"; the design detects d_z ≥ {power.detectable:.2f} with {PERCENT_POWER} power "
            f"at α/m = {power.alpha_per_pair:.3g}"
        )
    if power.largest is not None and math.isfinite(power.seeds_for_largest):
        largest = power.largest
        better, worse = (largest.a, largest.b) if largest.d_z > 0 else (largest.b, largest.a)
        text += (
            f". The largest observed effect (|d_z| = {_number(abs(largest.d_z))}, "
            f"{better} over {worse}) would need ≈ "
            f"{int(power.seeds_for_largest)} seeds for {PERCENT_POWER} power"
        )
    return text + "."


def _friedman_sentence(result: FriedmanResult, alpha: float) -> str:
    ranks = sorted(result.mean_ranks.items(), key=lambda item: item[1])
    text = (
        f"Friedman over all {result.blocks} (problem, seed) blocks: χ² = "
        f"{result.statistic:.3g}, p = {result.p:.3g}; mean ranks (1 = best) "
        + ", ".join(f"{name} {rank:.2f}" for name, rank in ranks)
    )
    names = result.names
    differing = [
        f"{a}–{b}"
        for i, a in enumerate(names)
        for b in names[i + 1 :]
        if float(result.posthoc.loc[a, b]) < alpha
    ]
    if result.p >= alpha:
        return text + ": no difference in ranks is detectable."
    if differing:
        return text + f"; Conover post-hoc (Holm) separates {_names(differing)}."
    return text + "; no pair is separated by the Conover post-hoc test (Holm)."


def verdict(
    targets: Sequence[TargetResult],
    comparisons: Sequence[PairedComparison],
    friedman_result: FriedmanResult | None,
    powers: Sequence[PowerResult],
    alpha: float = ALPHA,
) -> str:
    """The benchmark's conclusions as Markdown paragraphs: per problem who has the lowest ERT at
    which targets and which pairs differ (or what the design could not detect), then Friedman."""
    problems = list(dict.fromkeys([t.problem for t in targets] + [c.problem for c in comparisons]))
    power_of = {p.problem: p for p in powers}
    paragraphs = []
    for problem in problems:
        sentences = []
        results = [t for t in targets if t.problem == problem]
        if results:
            sentences.append(_ert_sentence(problem, results))
        pairs = [c for c in comparisons if c.problem == problem]
        if pairs:
            sentences.append(_test_sentence(problem, pairs, power_of.get(problem), alpha))
        paragraphs.append(" ".join(sentences))
    if friedman_result is not None:
        paragraphs.append(_friedman_sentence(friedman_result, alpha))
    return "\n\n".join(paragraphs)
