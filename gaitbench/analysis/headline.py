"""Who won, at a glance: the one-line verdict and the per-optimiser summary of a sweep.

One source for the report's first line and for what a tracker shows on a sweep's parent run
(the MLflow plugin's ``summary/<optimiser>/...`` metrics and run description). The sentence is
drawn from the benchmark section's paired tests (:mod:`.section`, :mod:`.benchmark`), so the
headline never says more than the tests behind the report's verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from gaitbench.analysis.benchmark import _names
from gaitbench.analysis.stats import confidence_interval, first_goal_evaluation, median_iqr
from gaitbench.results import schema

if TYPE_CHECKING:
    from gaitbench.analysis.report import ReportData
    from gaitbench.analysis.section import Benchmark


@dataclass
class Headline:
    """The sweep's answer."""

    #: One sentence (Markdown): who wins, by how much, with what confidence, or that no
    #: difference is detectable.
    sentence: str
    #: The optimiser with the highest mean final best fitness on the headline's problem.
    leader: str | None
    #: The leader, if the paired tests separate it from every other optimiser; else None.
    winner: str | None
    problem: str
    #: ``summary/<optimiser>/<statistic>`` -> value, finite values only.
    metrics: dict[str, float] = field(default_factory=dict)
    #: The benchmark section's full verdict (Markdown paragraphs).
    verdict: str = ""


def _summary(optimizer: str, records: list) -> dict[str, float]:
    finals = [r.metric(schema.FINAL_BEST) for r in records]
    mean, half = confidence_interval(finals)
    median, _, _ = median_iqr(finals)
    hits = np.array([first_goal_evaluation(r.evaluations) for r in records], dtype=float)
    reached = np.isfinite(hits)
    values = {
        "seeds": float(len(records)),
        "final_best_fitness_mean": mean,
        "final_best_fitness_median": median,
        "final_best_fitness_ci_low": mean - half,
        "final_best_fitness_ci_high": mean + half,
        "success_rate": float(reached.mean()) if hits.size else math.nan,
        "evaluations_to_goal_median": float(np.median(hits[reached]))
        if reached.any()
        else math.nan,
    }
    return {
        schema.summary_metric(optimizer, key): float(value)
        for key, value in values.items()
        if math.isfinite(value)
    }


def headline(data: ReportData, bench: Benchmark | None = None) -> Headline:
    """The verdict of ``data`` on its paper problem (else its first problem), from the paired
    Wilcoxon tests of ``bench`` (computed here when not given)."""
    from gaitbench.analysis import section
    from gaitbench.analysis.report import _paper_problem
    from gaitbench.analysis.runs import problem_name

    bench = bench if bench is not None else section.analyse(data)
    paper = _paper_problem(data)
    groups = paper.groups()
    problem = problem_name(paper.runs[0]) if paper.runs else "?"
    metrics: dict[str, float] = {}
    means: dict[str, float] = {}
    for name, records in groups.items():
        metrics.update(_summary(name, records))
        means[name] = confidence_interval([r.metric(schema.FINAL_BEST) for r in records])[0]
    ranked = sorted((m, n) for n, m in means.items() if math.isfinite(m))[::-1]
    if not ranked:
        return Headline("No run has a final best fitness.", None, None, problem, metrics)
    best_mean, leader = ranked[0]
    seeds = len(groups[leader])
    if len(ranked) == 1:
        sentence = (
            f"Only **{leader}** ran on **{problem}** ({seeds} seeds): mean final best fitness "
            f"{best_mean:.3g}."
        )
        return Headline(sentence, leader, None, problem, metrics, bench.verdict)
    runner_mean, runner = ranked[1]
    pairs = [c for c in bench.comparisons if c.problem == problem and leader in (c.a, c.b)]
    against = {c.b if c.a == leader else c.a: c for c in pairs}
    beaten = [
        other
        for other, c in against.items()
        if c.significant(bench.alpha) and (c.rank_biserial > 0) == (c.a == leader)
    ]
    closest = against.get(runner)
    n = closest.n if closest else seeds
    p = f"p_Holm = {closest.p_holm:.2g}" if closest and math.isfinite(closest.p_holm) else "no test"
    gap = f"{best_mean:.3g} vs {runner_mean:.3g} for {runner}, +{best_mean - runner_mean:.2g}"
    if len(beaten) == len(ranked) - 1:
        sentence = (
            f"**{leader} wins** on **{problem}**: mean final best fitness {gap} "
            f"(paired Wilcoxon, {p}, {n} seeds; better than every other optimiser at "
            f"α = {bench.alpha})."
        )
        winner: str | None = leader
    else:
        sentence = (
            f"**No winner is detectable** on **{problem}**: {leader} has the highest mean final "
            f"best fitness ({gap}), but the paired Wilcoxon test does not separate it from "
            f"{_names([o for _, o in ranked[1:] if o not in beaten])} ({p} against {runner}, "
            f"{n} seeds, α = {bench.alpha})."
        )
        winner = None
    return Headline(sentence, leader, winner, problem, metrics, bench.verdict)
