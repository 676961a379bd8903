"""The benchmark section's numbers, computed once from the report's runs (:class:`Benchmark`):
runtimes and ERT, the fixed-target and paired tests corrected in one family, Friedman, the power
of each pair's test and the verdict written from them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from gaitbench.analysis.power import PairPower, resampled_power, seeds_for_power
from gaitbench.analysis.runs import ProblemRun, by_problem, paired_table, problem_run
from gaitbench.analysis.runtimes import TargetResult, target_results
from gaitbench.analysis.significance import (
    FriedmanResult,
    PairedComparison,
    PosthocPair,
    TargetComparison,
    TargetStatus,
    apply_family,
    friedman,
    paired_tests,
    target_tests,
)
from gaitbench.analysis.stats import ALPHA
from gaitbench.analysis.verdict import family_sentence, verdict_paragraphs
from gaitbench.results import schema

if TYPE_CHECKING:
    from gaitbench.analysis.data import ReportData


@dataclass
class Benchmark:
    """Every number of the benchmark section."""

    grouped: dict[str, dict[str, list[ProblemRun]]]
    #: problem -> its target ladder (the first run's; runs of one problem share it).
    ladders: dict[str, tuple[float, ...]]
    #: Runs without evaluations.csv: no runtimes, so out of the fixed-target statistics.
    untraced: list[str]
    targets: list[TargetResult]
    comparisons: list[PairedComparison]
    #: problem -> the seeds every optimiser ran on it (the paired blocks).
    seeds: dict[str, list[str]]
    powers: list[PairPower]
    friedman: FriedmanResult | None
    #: Per (problem, target): whether it discriminates, and the success and runtime tests.
    statuses: list[TargetStatus] = field(default_factory=list)
    target_comparisons: list[TargetComparison] = field(default_factory=list)
    posthoc_pairs: list[PosthocPair] = field(default_factory=list)
    #: The value every test ranks by (gaitbench.analysis.ranking).
    key: str = schema.FINAL_BEST
    family: str = "all"
    #: Testable tests per family (``all``, or each problem).
    family_sizes: dict[str, int] = field(default_factory=dict)
    #: problem -> (tested winner by the ranked value, as optimised), None where none.
    winners: dict[str, tuple[str | None, str | None]] = field(default_factory=dict)
    alpha: float = ALPHA
    verdict: str = field(default="")

    @property
    def optimizers(self) -> list[str]:
        return list(dict.fromkeys(o for optimizers in self.grouped.values() for o in optimizers))

    def traced(self, problem: str, optimizer: str) -> list[ProblemRun]:
        return [r for r in self.grouped[problem].get(optimizer, []) if r.fitness.size]

    def budget(self, problem: str) -> int:
        return max(r.budget for runs in self.grouped[problem].values() for r in runs)

    def level(self, problem: str) -> float:
        """Holm's strictest level α/m in the family of ``problem``'s tests: the planning level."""
        size = self.family_sizes.get("all" if self.family == "all" else problem, 1)
        return self.alpha / max(size, 1)

    def pooled_runtimes(self, optimizer: str) -> np.ndarray:
        """Runtimes of every (problem, target, seed) triple of one optimiser."""
        pooled = [
            run.runtimes(self.ladders[problem])
            for problem in self.grouped
            for run in self.traced(problem, optimizer)
        ]
        return np.concatenate(pooled) if pooled else np.zeros(0)


def problem_runs(data: ReportData, key: str) -> list[ProblemRun]:
    """The report's runs ranked by ``key``, each named by its protocol (the problem, and what
    differs from another protocol of the same problem)."""
    from gaitbench.analysis.ranking import labels, protocol

    names = labels([protocol(r) for r in data.runs])
    return [
        problem_run(record, key, names[protocol(record)])
        for records in data.groups().values()
        for record in records
    ]


def analyse(data: ReportData, alpha: float = ALPHA, family: str = "all") -> Benchmark:
    """Runtimes, ERT, the fixed-target and paired tests, Friedman, all corrected in one
    declared ``family`` (:data:`gaitbench.analysis.significance.FAMILIES`), and their power."""
    from gaitbench.analysis.ranking import ranking_key

    key = ranking_key(data.runs)
    runs = problem_runs(data, key)
    grouped = by_problem(runs)
    ladders = {problem: next(iter(o.values()))[0].targets for problem, o in grouped.items()}
    targets, comparisons, statuses, target_comparisons, seeds = [], [], [], [], {}
    differences: dict[tuple[str, str, str], np.ndarray] = {}
    for problem, optimizers in grouped.items():
        for name, records in optimizers.items():
            traced = [r for r in records if r.fitness.size]
            if ladders[problem] and traced:
                rt = np.array([r.runtimes(ladders[problem]) for r in traced])
                spent = np.array([r.spent for r in traced], dtype=float)
                targets += target_results(problem, name, ladders[problem], rt, spent)
        if len(optimizers) < 2:
            continue
        seeds[problem], table = paired_table(optimizers)
        comparisons += paired_tests(problem, table)
        for i, a in enumerate(table):
            for b in list(table)[i + 1 :]:
                differences[(problem, a, b)] = table[a] - table[b]
        fixed = _fixed_target(problem, optimizers, seeds[problem], ladders[problem])
        if fixed:
            budget = max(r.budget for rs in optimizers.values() for r in rs)
            found = target_tests(problem, ladders[problem], *fixed, budget)
            statuses += found[0]
            target_comparisons += found[1]
    result = friedman(*_friedman_blocks(grouped))
    posthoc = _posthoc_pairs(result)
    tests = [*comparisons, *target_comparisons, *posthoc]
    sizes = apply_family(tests, family)
    if result is not None:
        for pair in posthoc:
            result.posthoc.loc[pair.a, pair.b] = result.posthoc.loc[pair.b, pair.a] = pair.p_holm
    bench = Benchmark(
        grouped=grouped,
        ladders=ladders,
        untraced=[r.run_id for r in runs if not r.fitness.size],
        targets=targets,
        comparisons=comparisons,
        seeds=seeds,
        powers=[],
        friedman=result,
        statuses=statuses,
        target_comparisons=target_comparisons,
        posthoc_pairs=posthoc,
        key=key,
        family=family,
        family_sizes=sizes,
        alpha=alpha,
    )
    ranked, optimised = tested_winners(grouped), tested_winners(grouped, "as_optimised")
    bench.winners = {problem: (ranked.get(problem), optimised.get(problem)) for problem in grouped}
    bench.powers = [
        _power(c, differences[(c.problem, c.a, c.b)], bench.level(c.problem), alpha)
        for c in comparisons
    ]
    bench.verdict = verdict_paragraphs(
        statuses,
        target_comparisons,
        comparisons,
        bench.powers,
        result,
        family_sentence(family, sizes, tests, alpha),
        {problem: bench.level(problem) for problem in grouped},
        alpha,
    )
    return bench


def tested_winners(
    grouped: dict[str, dict[str, list[ProblemRun]]],
    value: str = "final_best",
    alpha: float = ALPHA,
) -> dict[str, str | None]:
    """Per problem, the optimiser with the highest paired mean of ``value`` if the Wilcoxon
    tests (Holm over every problem's pairs, the same family for either value) separate it
    from every other: how the winner is compared between the ranked value and as optimised."""
    comparisons, means = [], {}
    for problem, optimizers in grouped.items():
        if len(optimizers) < 2:
            continue
        table = paired_table(optimizers, value)[1]
        means[problem] = {name: float(np.mean(values)) for name, values in table.items()}
        comparisons += paired_tests(problem, table)
    apply_family(comparisons)
    winners: dict[str, str | None] = {}
    for problem, problem_means in means.items():
        leader = max(problem_means, key=lambda name: problem_means[name])
        beaten = [
            c
            for c in comparisons
            if c.problem == problem
            and leader in (c.a, c.b)
            and c.significant(alpha)
            and (c.rank_biserial > 0) == (c.a == leader)
        ]
        winners[problem] = leader if len(beaten) == len(problem_means) - 1 else None
    return winners


def _power(c: PairedComparison, differences: np.ndarray, level: float, alpha: float) -> PairPower:
    """The power of one pair's test at its observed differences; the seeds 80 % would need
    only for a pair not detected (a detected one needs no more)."""
    power = resampled_power(differences, c.n, level)
    seeds = math.nan
    if not c.significant(alpha) and np.any(differences):
        seeds = seeds_for_power(differences, level)
    return PairPower(c.problem, c.a, c.b, c.n, level, power, seeds)


def _fixed_target(
    problem: str,
    optimizers: dict[str, list[ProblemRun]],
    seeds: list[str],
    ladder: tuple[float, ...],
):
    """Seeds x targets runtimes and generation-1 sizes per optimiser on the paired seeds, or
    None without a ladder or without every run's evaluations."""
    if not ladder or not seeds:
        return None
    runtimes, first = {}, {}
    for name, records in optimizers.items():
        by_seed = {r.seed: r for r in records}
        chosen = [by_seed[s] for s in seeds]
        if not all(r.fitness.size for r in chosen):
            return None
        runtimes[name] = np.array([r.runtimes(ladder) for r in chosen])
        first[name] = np.array([r.first_generation for r in chosen], dtype=float)
    return runtimes, first


def _posthoc_pairs(result: FriedmanResult | None) -> list[PosthocPair]:
    if result is None:
        return []
    names = result.names
    return [
        PosthocPair(a, b, float(result.posthoc.loc[a, b]))
        for i, a in enumerate(names)
        for b in names[i + 1 :]
    ]


def _friedman_blocks(grouped: dict[str, dict[str, list[ProblemRun]]]):
    """(optimisers, blocks x optimisers ranked values) over every (problem, seed) that all
    optimisers of the sweep ran."""
    names = list(dict.fromkeys(o for optimizers in grouped.values() for o in optimizers))
    rows = []
    for optimizers in grouped.values():
        if set(optimizers) != set(names):
            continue
        _, table = paired_table(optimizers)
        rows += list(np.column_stack([table[name] for name in names]))
    return names, np.array(rows, dtype=float).reshape(len(rows), len(names))
