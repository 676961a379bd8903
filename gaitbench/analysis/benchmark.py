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

from gaitbench.analysis.stats import holm, vargha_delaney_a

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
            a12=vargha_delaney_a(table[a], table[b]),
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
    #: Conover p-values, optimisers x optimisers (a pandas DataFrame): raw from
    #: :func:`friedman`, Holm-adjusted in the report's family once :func:`apply_family` ran.
    posthoc: Any = field(repr=False)


def friedman(names: Sequence[str], blocks: np.ndarray) -> FriedmanResult | None:
    """Friedman's test (scipy) on a blocks x optimisers table of ranked values, mean ranks, and
    the Conover–Friedman post-hoc test's raw p-values (scikit-posthocs), to be corrected in the
    report's family. None for fewer than
    three optimisers (Friedman needs three; the Wilcoxon tests cover two) or two blocks."""
    import pandas as pd
    import scikit_posthocs as sp
    from scipy import stats

    table = np.asarray(blocks, dtype=float)
    if table.ndim != 2 or table.shape[1] < 3 or table.shape[0] < 2:
        return None
    result = stats.friedmanchisquare(*table.T)
    ranks = stats.rankdata(-table, axis=1).mean(axis=0)
    posthoc = sp.posthoc_conover_friedman(pd.DataFrame(table, columns=list(names)), p_adjust=None)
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


# --- fixed-target tests: success and runtime, paired by seed --------------------------------


def censored(runtimes: Sequence[float], budget: int) -> np.ndarray:
    """Runtimes with every unsolved run at budget + 1: tied with each other, above every solved
    run, so a rank test orders them last without inventing a runtime."""
    rt = np.asarray(runtimes, dtype=float)
    return np.where(np.isfinite(rt), rt, budget + 1.0)


@dataclass
class TargetComparison:
    """Two optimisers at one target of one problem, paired by seed: ``success`` (exact
    McNemar) or ``runtime`` (Wilcoxon signed-rank on censored runtimes)."""

    problem: str
    target: float
    test: str
    a: str
    b: str
    n: int
    #: Seeds on which A did better than B (success: solved and B did not; runtime: sooner).
    a_better: int
    b_better: int
    p: float
    p_holm: float = math.nan

    def significant(self, alpha: float = ALPHA) -> bool:
        return bool(np.isfinite(self.p_holm) and self.p_holm < alpha)

    @property
    def better(self) -> tuple[str, str]:
        return (self.a, self.b) if self.a_better >= self.b_better else (self.b, self.a)


def mcnemar(solved_a: Sequence[bool], solved_b: Sequence[bool]) -> tuple[int, int, float]:
    """Exact McNemar on success per seed pair: the binomial test (scipy) of the discordant
    seeds, A only against B only; NaN p without a discordant seed (nothing to test)."""
    from scipy import stats

    a, b = np.asarray(solved_a, bool), np.asarray(solved_b, bool)
    a_only, b_only = int((a & ~b).sum()), int((b & ~a).sum())
    if a_only + b_only == 0:
        return a_only, b_only, math.nan
    return a_only, b_only, float(stats.binomtest(a_only, a_only + b_only).pvalue)


def runtime_test(rt_a: Sequence[float], rt_b: Sequence[float], budget: int):
    """Two-sided Wilcoxon signed-rank (scipy, as :func:`paired_tests`) on the paired runtimes
    censored at the budget (:func:`censored`); (A sooner, B sooner, p), NaN p when they agree
    on every seed."""
    from scipy import stats

    a, b = censored(rt_a, budget), censored(rt_b, budget)
    d = b - a
    if not np.any(d):
        return int((d > 0).sum()), int((d < 0).sum()), math.nan
    result = stats.wilcoxon(b, a, zero_method=ZERO_METHOD, method=wilcoxon_method(d))
    return int((d > 0).sum()), int((d < 0).sum()), float(result.pvalue)


@dataclass
class TargetStatus:
    """Whether a target of a problem can tell the optimisers apart."""

    problem: str
    target: float
    seeds: int
    #: Seeds on which every optimiser reached the target inside the shared generation 1.
    first_generation_seeds: int

    @property
    def discriminating(self) -> bool:
        return self.first_generation_seeds < self.seeds


def target_tests(
    problem: str,
    targets: Sequence[float],
    runtimes_by_optimizer: dict[str, np.ndarray],
    first_generation: dict[str, np.ndarray],
    budget: int,
) -> tuple[list[TargetStatus], list[TargetComparison]]:
    """Per target: how many seeds every optimiser solved inside generation 1, and, at targets
    that discriminate, the success and runtime tests of every pair (``runtimes_by_optimizer``:
    seeds x targets, seeds aligned; ``first_generation``: each run's generation-1 size)."""
    names = list(runtimes_by_optimizer)
    statuses, tests = [], []
    for column, target in enumerate(targets):
        rt = {name: runtimes_by_optimizer[name][:, column] for name in names}
        inside = np.all([rt[n] <= first_generation[n] for n in names], axis=0)
        status = TargetStatus(problem, float(target), int(inside.size), int(inside.sum()))
        statuses.append(status)
        if not status.discriminating:
            continue
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                n = rt[a].size
                a_only, b_only, p = mcnemar(np.isfinite(rt[a]), np.isfinite(rt[b]))
                tests.append(
                    TargetComparison(problem, float(target), "success", a, b, n, a_only, b_only, p)
                )
                sooner_a, sooner_b, p = runtime_test(rt[a], rt[b], budget)
                tests.append(
                    TargetComparison(
                        problem, float(target), "runtime", a, b, n, sooner_a, sooner_b, p
                    )
                )
    return statuses, tests


# --- the family ----------------------------------------------------------------------------------

#: ``all``: every pairwise test of the report over all its problems, Holm together (the
#: default); ``per-problem``: Holm within each problem's tests, and the report says so.
FAMILIES = ("all", "per-problem")
#: The family name of the Friedman post-hoc pairs, which span every problem.
ACROSS_PROBLEMS = "all problems (Friedman post-hoc)"


@dataclass
class PosthocPair:
    """One pair of the Conover–Friedman post-hoc test, over every (problem, seed) block."""

    a: str
    b: str
    p: float
    p_holm: float = math.nan
    problem: str = ACROSS_PROBLEMS


def apply_family(tests: Sequence[Any], family: str = "all") -> dict[str, int]:
    """Holm over the family of each test (its ``p``, into its ``p_holm``); returns the testable
    tests per family (NaN p: nothing to test, left out)."""
    groups: dict[str, list[Any]] = {}
    for test in tests:
        groups.setdefault("all" if family == "all" else test.problem, []).append(test)
    sizes = {}
    for name, members in groups.items():
        adjusted = holm([t.p for t in members])
        for test, value in zip(members, adjusted, strict=True):
            test.p_holm = float(value)
        sizes[name] = int(np.isfinite([t.p for t in members]).sum())
    return sizes


# --- the verdict: sentences generated from the tests, never beyond them ---------------------


def _number(value: float, digits: int = 3) -> str:
    if math.isinf(value):
        return "∞"
    return f"{value:.{digits}g}"


def _names(items: Sequence[str]) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def family_sentence(family: str, sizes: dict[str, int], tests: Sequence[Any], alpha: float) -> str:
    """The family the verdict's claims are corrected in, with its size."""
    kinds = {
        "Wilcoxon tests on the ranked value": sum(isinstance(t, PairedComparison) for t in tests),
        "exact McNemar tests on success": sum(
            isinstance(t, TargetComparison) and t.test == "success" for t in tests
        ),
        "Wilcoxon tests on censored runtimes": sum(
            isinstance(t, TargetComparison) and t.test == "runtime" for t in tests
        ),
        "Conover–Friedman post-hoc pairs": sum(isinstance(t, PosthocPair) for t in tests),
    }
    listed = ", ".join(
        f"{count} {kind if count != 1 else kind.replace('tests', 'test').replace('pairs', 'pair')}"
        for kind, count in kinds.items()
        if count
    )
    untested = sum(not np.isfinite(t.p) for t in tests)
    left_out = (
        f"; {untested} comparisons with nothing to test (equal on every seed) are left out"
        if untested
        else ""
    )
    if family == "all":
        return (
            f"**Family:** every pairwise comparison this report makes, over all its problems "
            f"({listed}): {_tests(sizes.get('all', 0))}, Holm-corrected together at α = {alpha}"
            f"{left_out}. Adding an optimiser or a problem adds tests to the family, so a claim "
            "can weaken; it is never corrected over fewer tests than the report holds."
        )
    per = ", ".join(f"{name}: {size}" for name, size in sizes.items())
    return (
        f"**Family: per problem** (as asked): Holm within each problem's tests ({per}; "
        f"{listed}) at α = {alpha}{left_out}. A claim here is not corrected for the other "
        "problems of the report."
    )


def _tests(n: int) -> str:
    return f"{n} test" + ("s" if n != 1 else "")


def _target_list(values: Sequence[float]) -> str:
    plural = "s" if len(values) > 1 else ""
    return f"target{plural} {_names([_number(v) for v in values])}"


def _target_sentences(
    problem: str,
    statuses: Sequence[TargetStatus],
    tests: Sequence[TargetComparison],
    alpha: float,
    level: float,
) -> list[str]:
    sentences = []
    flat = [s.target for s in statuses if not s.discriminating]
    if flat:
        one = len(flat) == 1
        sentences.append(
            f"On **{problem}**, {_target_list(flat)} "
            f"{'discriminates' if one else 'discriminate'} nothing: every run reached "
            f"{'it' if one else 'them'} inside the shared generation 1, so "
            f"{'it names' if one else 'they name'} no winner."
        )
    partial = [s for s in statuses if s.discriminating and s.first_generation_seeds]
    for status in partial:
        sentences.append(
            f"At target {_number(status.target)} every optimiser reached it inside generation 1 "
            f"on {status.first_generation_seeds} of {status.seeds} seeds (ties in its tests)."
        )
    claims = []
    for test in tests:
        if not test.significant(alpha):
            continue
        better, worse = test.better
        counts = f"{max(test.a_better, test.b_better)} seeds to {min(test.a_better, test.b_better)}"
        if test.test == "success":
            claims.append(
                f"{better} reaches {_number(test.target)} on more seeds than {worse} ({counts}, "
                f"exact McNemar p_Holm = {test.p_holm:.3g})"
            )
        else:
            claims.append(
                f"{better} reaches {_number(test.target)} sooner than {worse} ({counts}, "
                f"Wilcoxon on runtimes censored at the budget, p_Holm = {test.p_holm:.3g})"
            )
    discriminating = [s.target for s in statuses if s.discriminating]
    if claims:
        sentences.append(f"Fixed target on **{problem}**: " + "; ".join(claims) + ".")
    elif discriminating:
        tested = [t for t in tests if np.isfinite(t.p_holm)]
        smallest = min((t.p_holm for t in tested), default=math.nan)
        tail = f" (smallest p_Holm {smallest:.3g})" if np.isfinite(smallest) else ""
        n = statuses[0].seeds
        if min_attainable_p(n) >= level:
            tail += (
                f", and none can be: with {n} seeds neither test's p can fall below "
                f"{min_attainable_p(n):.3g}, above α/m = {level:.3g}"
            )
        sentences.append(
            f"Fixed target on **{problem}**, {_target_list(discriminating)}: no optimiser is "
            f"detected to reach a target more often (exact McNemar) or sooner (Wilcoxon on "
            f"runtimes censored at the budget) than another{tail}; ERTs are descriptive only."
        )
    return sentences


def _pair_text(c: PairedComparison) -> str:
    better, worse = (c.a, c.b) if c.rank_biserial >= 0 else (c.b, c.a)
    return (
        f"{better} > {worse} (p_Holm = {c.p_holm:.3g}, r = {abs(c.rank_biserial):.2f}, "
        f"A = {max(c.a12, 1 - c.a12):.2f})"
    )


def _power_text(powers: Sequence[PairPower]) -> str:
    if not powers:
        return ""
    level = powers[0].level
    n = powers[0].n
    shown = sorted(powers, key=lambda p: -p.power)
    listed = ", ".join(f"{p.a} vs {p.b} {p.power:.2f}" for p in shown[:3])
    if len(shown) > 3:
        listed += f", the other {len(shown) - 3} ≤ {shown[3].power:.2f}"
    best = shown[0]
    needed = (
        f"; at the most powerful pair's differences 80 % power needs ≈ {int(best.seeds)} seeds"
        if np.isfinite(best.seeds)
        else "; 80 % power is out of reach within 400 seeds at their differences"
        if not np.isnan(best.seeds)
        else ""
    )
    return (
        f" (power of the Wilcoxon test against differences like the observed ones, resampled "
        f"at {n} seeds and α/m = {level:.3g}: {listed}{needed})"
    )


def _test_sentence(
    problem: str,
    comparisons: Sequence[PairedComparison],
    powers: Sequence[PairPower],
    alpha: float,
) -> str:
    significant = [c for c in comparisons if c.significant(alpha)]
    others = [c for c in comparisons if not c.significant(alpha)]
    n = comparisons[0].n if comparisons else 0
    head = f"Paired Wilcoxon on the ranked value on **{problem}** ({n} seeds): "
    parts = [_pair_text(c) for c in significant]
    of = {(p.a, p.b): p for p in powers}
    undetected = [of[(c.a, c.b)] for c in others if (c.a, c.b) in of]
    if others:
        pairs = (
            _names([f"{c.a}–{c.b}" for c in others])
            if len(others) <= 3
            else (f"the other {len(others)} pairs" if significant else f"all {len(others)} pairs")
        )
        text = f"a difference is not detected for {pairs}"
        level = undetected[0].level if undetected else alpha
        if min_attainable_p(n) >= level:
            text += (
                f", and none can be: with {n} seeds the smallest attainable p is "
                f"{min_attainable_p(n):.3g}, not below α/m = {level:.3g}"
            )
        else:
            text += _power_text(undetected)
        parts.append(text)
    return head + "; ".join(parts) + "."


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
        return text + ": a difference in ranks is not detected."
    if differing:
        return (
            text
            + f"; the Conover post-hoc test (Holm, in the family) separates {_names(differing)}."
        )
    return text + "; no pair is separated by the Conover post-hoc test (Holm, in the family)."


def verdict(
    statuses: Sequence[TargetStatus],
    target_comparisons: Sequence[TargetComparison],
    comparisons: Sequence[PairedComparison],
    powers: Sequence[PairPower],
    friedman_result: FriedmanResult | None,
    family: str,
    levels: dict[str, float],
    alpha: float = ALPHA,
) -> str:
    """The benchmark's conclusions as Markdown paragraphs, each claim a test of the family
    that rejected (``family`` is its sentence, ``levels`` each problem's α/m): per problem
    the fixed-target claims, the pairs the tests separate on the ranked value and, for the
    others, "not detected" with the power the design had; then Friedman. Nothing else."""
    problems = list(dict.fromkeys([s.problem for s in statuses] + [c.problem for c in comparisons]))
    paragraphs = [family] if family else []
    for problem in problems:
        sentences = _target_sentences(
            problem,
            [s for s in statuses if s.problem == problem],
            [t for t in target_comparisons if t.problem == problem],
            alpha,
            levels.get(problem, alpha),
        )
        pairs = [c for c in comparisons if c.problem == problem]
        if pairs:
            sentences.append(
                _test_sentence(problem, pairs, [p for p in powers if p.problem == problem], alpha)
            )
        if sentences:
            paragraphs.append(" ".join(sentences))
    if friedman_result is not None:
        paragraphs.append(_friedman_sentence(friedman_result, alpha))
    return "\n\n".join(paragraphs)
