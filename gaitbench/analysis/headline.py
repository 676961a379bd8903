"""Who won, at a glance: the one-line verdict and the per-optimiser summary of a sweep.

One source for the report's first line and for what a tracker shows on a sweep's parent run
(the MLflow plugin's ``summary/<optimiser>/...`` metrics and run description). The sentence is
drawn from the benchmark section's paired tests (:mod:`.benchmark_analysis`), so the headline
never says more than the tests behind the report's verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from gaitbench.analysis.ranking import AS_OPTIMISED, RANKING_NOUNS
from gaitbench.analysis.significance import PairedComparison, apply_family, paired_tests
from gaitbench.analysis.stats import ALPHA, confidence_interval, median_iqr
from gaitbench.analysis.verdict import and_list
from gaitbench.results import schema

if TYPE_CHECKING:
    from gaitbench.analysis.benchmark_analysis import Benchmark
    from gaitbench.analysis.data import ReportData


@dataclass
class Headline:
    """The sweep's answer."""

    #: One sentence (Markdown): who wins, by how much, with what confidence, or that no
    #: difference is detectable.
    sentence: str
    #: The optimiser with the highest mean ranked value on the headline's problem.
    leader: str | None
    #: The leader, if the family's paired tests separate it from every other optimiser.
    winner: str | None
    problem: str
    #: ``summary/<optimiser>/<statistic>`` -> value, finite values only.
    metrics: dict[str, float] = field(default_factory=dict)
    #: The benchmark section's full verdict (Markdown paragraphs).
    verdict: str = ""
    #: The value every ranking reads (gaitbench.analysis.ranking.ranking_key).
    key: str = schema.FINAL_BEST


def goal_evaluation(record) -> float:
    """Evaluations a run spent until a walk first reached the goal (∞ if none did): its
    ``budget/evaluations_to_goal``, or for a run logged before that metric its evaluations."""
    logged = record.metric(schema.EVALUATIONS_TO_GOAL)
    return logged if math.isfinite(logged) else schema.first_goal_evaluation(record.evaluations)


def _summary(optimizer: str, records: list, key: str) -> dict[str, float]:
    """The parent run's metrics of one optimiser: the ranked value's statistics (under the
    metric names trackers have shown since before the true value), and the value as optimised
    beside them."""
    finals = [r.metric(key) for r in records]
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
        "as_optimised_mean": confidence_interval([r.metric(AS_OPTIMISED) for r in records])[0],
        "success_rate": float(reached.mean()) if hits.size else math.nan,
        "evaluations_to_goal_median": float(np.median(hits[reached]))
        if reached.any()
        else math.nan,
    }
    return {
        schema.summary_metric(optimizer, statistic): float(value)
        for statistic, value in values.items()
        if math.isfinite(value)
    }


def _paired(data: ReportData, key: str, problem: str) -> list[PairedComparison]:
    """The paired Wilcoxon tests of every problem from final metrics alone, Holm over all of
    them (the default family without the fixed-target tests); those of ``problem``."""
    from gaitbench.analysis.benchmark_analysis import problem_runs
    from gaitbench.analysis.runs import by_problem, paired_table

    comparisons = []
    for name, optimizers in by_problem(problem_runs(data, key)).items():
        if len(optimizers) >= 2:
            comparisons += paired_tests(name, paired_table(optimizers)[1])
    apply_family(comparisons)
    return [c for c in comparisons if c.problem == problem]


def _against(
    comparisons: list[PairedComparison], problem: str, leader: str
) -> dict[str, PairedComparison]:
    pairs = [c for c in comparisons if c.problem == problem and leader in (c.a, c.b)]
    return {c.b if c.a == leader else c.a: c for c in pairs}


def _beaten(against: dict[str, PairedComparison], alpha: float) -> list[str]:
    """The optimisers the leader's paired tests separate it from, in its favour."""
    return [
        other
        for other, c in against.items()
        if c.significant(alpha) and (c.rank_biserial > 0) == (c.b == other)
    ]


def supported_winner(bench: Benchmark, problem: str, data: ReportData) -> str | None:
    """The optimiser with the highest mean ranked value on one protocol (``problem``, its
    report name) if its paired tests in the family separate it from every other; else None.
    The only row a table may bold."""
    groups = data.groups()
    if len(groups) < 2:
        return None
    leader = next(iter(groups))
    beaten = _beaten(_against(bench.comparisons, problem, leader), bench.alpha)
    return leader if len(beaten) == len(groups) - 1 else None


def _seeds(n: int) -> str:
    return f"{n} seed" + ("s" if n != 1 else "")


def headline_protocol(data: ReportData) -> tuple[str, ReportData]:
    """The protocol the headline is about, by its report name, and its runs: the report's
    first section (the paper's protocol when the sweep has it)."""
    return next(iter(data.sections().items()), ("?", data))


def headline(data: ReportData, bench: Benchmark | None = None) -> Headline:
    """The verdict of ``data`` on its paper protocol (else its first), ranked by the report's
    one value, from the paired Wilcoxon tests of the benchmark section ``bench`` (in its
    family); without ``bench``, the same tests from the runs' final metrics alone, Holm over
    every problem's pairs (no runtimes, no full verdict: cheap enough for every job)."""
    from gaitbench.analysis.ranking import ranking_key

    key = bench.key if bench is not None else ranking_key(data.runs)
    problem, paper = headline_protocol(data)
    groups = paper.groups()
    metrics: dict[str, float] = {}
    means: dict[str, float] = {}
    for name, records in groups.items():
        metrics.update(_summary(name, records, key))
        means[name] = confidence_interval([r.metric(key) for r in records])[0]
    ranked = sorted((m, n) for n, m in means.items() if math.isfinite(m))[::-1]
    verdict = bench.verdict if bench is not None else ""
    if not ranked:
        return Headline(f"No run has a value `{key}`.", None, None, problem, metrics, verdict, key)
    best_mean, leader = ranked[0]
    seeds = len(groups[leader])
    value = f"mean {RANKING_NOUNS[key]}"
    if len(ranked) == 1:
        sentence = (
            f"Only **{leader}** ran on **{problem}** ({_seeds(seeds)}): {value} {best_mean:.3g}."
        )
        return Headline(sentence, leader, None, problem, metrics, verdict, key)
    runner_mean, runner = ranked[1]
    comparisons = bench.comparisons if bench is not None else _paired(data, key, problem)
    alpha = bench.alpha if bench is not None else ALPHA
    against = _against(comparisons, problem, leader)
    beaten = _beaten(against, alpha)
    closest = against.get(runner)
    n = closest.n if closest else seeds
    p = f"p_Holm = {closest.p_holm:.2g}" if closest and math.isfinite(closest.p_holm) else "no test"
    gap = f"{best_mean:.3g} vs {runner_mean:.3g} for {runner}, +{best_mean - runner_mean:.2g}"
    if math.isclose(best_mean, runner_mean, rel_tol=1e-9, abs_tol=1e-12):
        tied = and_list([o for m, o in ranked if math.isclose(m, best_mean, abs_tol=1e-12)])
        sentence = (
            f"**No winner is detectable** on **{problem}**: {tied} tie at a {value} of "
            f"{best_mean:.3g} ({_seeds(n)})."
        )
        return Headline(sentence, leader, None, problem, metrics, verdict, key)
    if len(beaten) == len(ranked) - 1:
        sentence = (
            f"**{leader} wins** on **{problem}**: {value} {gap} (paired Wilcoxon, {p} in the "
            f"report's family, {_seeds(n)}; better than every other optimiser at α = {alpha})."
        )
        winner: str | None = leader
    else:
        sentence = (
            f"**No winner is detectable** on **{problem}**: {leader} has the highest {value} "
            f"({gap}), but a difference from "
            f"{and_list([o for _, o in ranked[1:] if o not in beaten])} is not detected by the "
            f"paired Wilcoxon test ({p} against {runner} in the report's family, {_seeds(n)}, "
            f"α = {alpha})."
        )
        winner = None
    return Headline(sentence, leader, winner, problem, metrics, verdict, key)


def answer_table(answer: Headline) -> Any:
    """The sweep's answer per optimiser, for the terminal, best mean first: the ranked value's
    mean ± its Eq. 4 95 % interval, the mean as optimised beside it, the seeds that reached
    the goal, and the winner the family's tests support."""
    from rich.table import Table

    stats: dict[str, dict[str, float]] = {}
    for name, value in answer.metrics.items():
        _, optimizer, statistic = name.split("/", 2)
        stats.setdefault(optimizer, {})[statistic] = value
    ranked = sorted(stats, key=lambda o: -stats[o].get("final_best_fitness_mean", -math.inf))
    beside = answer.key != AS_OPTIMISED
    columns = ["optimiser", "seeds", f"{RANKING_NOUNS[answer.key]} ± 95 % CI"]
    columns += ["as optimised"] if beside else []
    table = Table(*columns, "reached the goal", title=f"Problem {answer.problem}")
    for optimizer in ranked:
        row = stats[optimizer]
        seeds = int(row.get("seeds", 0))
        mean = row.get("final_best_fitness_mean", math.nan)
        high = row.get("final_best_fitness_ci_high", math.nan)
        cells = [
            optimizer + (" (winner)" if optimizer == answer.winner else ""),
            str(seeds),
            f"{mean:.3f} ± {(high - mean):.3f}",
        ]
        cells += [f"{row.get('as_optimised_mean', math.nan):.3f}"] if beside else []
        success = row.get("success_rate", math.nan)
        cells.append(f"{round(success * seeds)} of {seeds}" if math.isfinite(success) else "–")
        table.add_row(*cells)
    table.caption = (
        f"{answer.winner} wins: the paired tests separate it from every other optimiser"
        if answer.winner
        else "No winner is detectable: the paired tests separate no optimiser from every other"
    )
    return table
