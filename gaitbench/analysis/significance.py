"""The report's tests, paired by seed: Wilcoxon signed-rank on the ranked value and on censored
runtimes, exact McNemar on success, Friedman with Conover's post-hoc, and Holm over the declared
family. Pure functions of arrays (conventions: Demšar 2006, docs/report.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gaitbench.analysis.runtimes import censored
from gaitbench.analysis.stats import ALPHA, cohen_dz, holm, rank_biserial, vargha_delaney_a

#: Zero differences (both optimisers ended on the same best, as happens when neither improves
#: on the shared initial population) count half for each side: all n seeds stay in the test
#: and a tie is evidence of no difference. The rank-biserial r uses the same convention.
ZERO_METHOD = "zsplit"


# --- paired tests over seeds ---------------------------------------------------------------------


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


# --- fixed-target tests: success and runtime, paired by seed --------------------------------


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
