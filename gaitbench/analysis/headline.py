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

from gaitbench.analysis import benchmark as bm
from gaitbench.analysis.benchmark import _names
from gaitbench.analysis.stats import confidence_interval, median_iqr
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


def goal_evaluation(record) -> float:
    """Evaluations a run spent until a walk first reached the goal (∞ if none did): its
    ``budget/evaluations_to_goal``, or for a run logged before that metric its evaluations."""
    logged = record.metric(schema.EVALUATIONS_TO_GOAL)
    return logged if math.isfinite(logged) else schema.first_goal_evaluation(record.evaluations)


def _summary(optimizer: str, records: list) -> dict[str, float]:
    finals = [r.metric(schema.FINAL_BEST) for r in records]
    mean, half = confidence_interval(finals)
    median, _, _ = median_iqr(finals)
    hits = np.array([goal_evaluation(r) for r in records], dtype=float)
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


def _paired(data: ReportData, problem: str) -> list[bm.PairedComparison]:
    """The benchmark section's paired tests on one problem, from final metrics alone."""
    from gaitbench.analysis.runs import by_problem, paired_table, problem_run

    grouped = by_problem([problem_run(r) for rs in data.groups().values() for r in rs])
    optimizers = grouped.get(problem, {})
    if len(optimizers) < 2:
        return []
    return bm.paired_tests(problem, paired_table(optimizers)[1])


def headline(data: ReportData, bench: Benchmark | None = None) -> Headline:
    """The verdict of ``data`` on its paper problem (else its first problem), from the paired
    Wilcoxon tests of the benchmark section ``bench``; without ``bench``, the same tests from
    the runs' final metrics alone (no runtimes, no full verdict: cheap enough for every job)."""
    from gaitbench.analysis.report import _paper_problem
    from gaitbench.analysis.runs import problem_name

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
        return Headline(sentence, leader, None, problem, metrics, bench.verdict if bench else "")
    runner_mean, runner = ranked[1]
    comparisons = bench.comparisons if bench is not None else _paired(data, problem)
    alpha = bench.alpha if bench is not None else bm.ALPHA
    verdict = bench.verdict if bench is not None else ""
    pairs = [c for c in comparisons if c.problem == problem and leader in (c.a, c.b)]
    against = {c.b if c.a == leader else c.a: c for c in pairs}
    beaten = [
        other
        for other, c in against.items()
        if c.significant(alpha) and (c.rank_biserial > 0) == (c.a == leader)
    ]
    closest = against.get(runner)
    n = closest.n if closest else seeds
    p = f"p_Holm = {closest.p_holm:.2g}" if closest and math.isfinite(closest.p_holm) else "no test"
    gap = f"{best_mean:.3g} vs {runner_mean:.3g} for {runner}, +{best_mean - runner_mean:.2g}"
    if math.isclose(best_mean, runner_mean, rel_tol=1e-9, abs_tol=1e-12):
        tied = _names([o for m, o in ranked if math.isclose(m, best_mean, abs_tol=1e-12)])
        sentence = (
            f"**No winner is detectable** on **{problem}**: {tied} tie at a mean final best "
            f"fitness of {best_mean:.3g} ({n} seeds)."
        )
        return Headline(sentence, leader, None, problem, metrics, verdict)
    if len(beaten) == len(ranked) - 1:
        sentence = (
            f"**{leader} wins** on **{problem}**: mean final best fitness {gap} "
            f"(paired Wilcoxon, {p}, {n} seeds; better than every other optimiser at "
            f"α = {alpha})."
        )
        winner: str | None = leader
    else:
        sentence = (
            f"**No winner is detectable** on **{problem}**: {leader} has the highest mean final "
            f"best fitness ({gap}), but the paired Wilcoxon test does not separate it from "
            f"{_names([o for _, o in ranked[1:] if o not in beaten])} ({p} against {runner}, "
            f"{n} seeds, α = {alpha})."
        )
        winner = None
    return Headline(sentence, leader, winner, problem, metrics, verdict)
