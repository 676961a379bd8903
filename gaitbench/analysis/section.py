"""The report's benchmark section: verdict, fixed-target tables, runtime ECDF, anytime curves,
paired tests, Friedman with its critical-difference diagram, and power.

:func:`analyse` computes everything once from a :class:`gaitbench.analysis.report.ReportData`;
:func:`plot` draws the figures and :func:`blocks` renders the section in the report's blocks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gaitbench.analysis.document import DASH, Block, Figure, Table, fmt_number
from gaitbench.analysis.figures import MIN_BAND_SEEDS, new_figure, optimizer_style, save_figure
from gaitbench.analysis.power import (
    PERCENT_POWER,
    PairPower,
    min_attainable_p,
    resampled_power,
    seeds_for_power,
)
from gaitbench.analysis.runs import ProblemRun, by_problem, paired_table, problem_run
from gaitbench.analysis.runtimes import RESAMPLES, TargetResult, ecdf_area, target_results
from gaitbench.analysis.significance import (
    ZERO_METHOD,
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
from gaitbench.analysis.stats import ALPHA, ecdf, quartiles
from gaitbench.analysis.verdict import family_sentence, verdict_paragraphs
from gaitbench.results import schema

if TYPE_CHECKING:
    from gaitbench.analysis.report import ReportData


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


# --- figures -------------------------------------------------------------------------------------


def plot(bench: Benchmark, folder: Path) -> dict[str, Path]:
    """The section's figures; the critical-difference diagram only when Friedman ran."""
    figures = {
        "runtime_ecdf": plot_runtime_ecdf(bench, folder / "runtime_ecdf.png"),
        "anytime_problems": plot_anytime_problems(bench, folder / "anytime_problems.png"),
    }
    if bench.friedman is not None:
        figures["critical_difference"] = plot_critical_difference(
            bench.friedman, folder / "critical_difference.png", bench.alpha
        )
    return figures


def plot_runtime_ecdf(bench: Benchmark, path: Path) -> Path:
    """cocopp's aggregated figure: share of (problem, target, seed) triples solved within x
    evaluations, x on a log axis, one line per optimiser."""
    budget = max((bench.budget(p) for p in bench.grouped), default=1)
    grid = np.arange(1, budget + 1)
    fig, axes = new_figure(width=7.0)
    ax = axes[0, 0]
    for i, name in enumerate(bench.optimizers):
        pooled = bench.pooled_runtimes(name)
        if pooled.size:
            label = f"{name} ({pooled.size} triples)"
            style = optimizer_style(i)
            ax.step(grid, ecdf(pooled, grid), where="post", label=label, lw=2, **style)
    ax.set_xscale("log")
    ax.set_xlabel("evaluations")
    ax.set_ylabel("share of (problem, target, seed) solved")
    ax.set_ylim(-0.03, 1.03)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small")
    return save_figure(fig, path)


def _traces(runs: Sequence[ProblemRun], budget: int) -> np.ndarray:
    """Best so far per evaluation 1..budget, one row per run; a run that stopped early (fixed
    target) holds its last best."""
    rows = []
    for run in runs:
        trace = run.best_so_far()[:budget]
        rows.append(np.concatenate([trace, np.full(budget - trace.size, trace[-1])]))
    return np.array(rows)


def plot_anytime_problems(bench: Benchmark, path: Path) -> Path:
    """Per problem, best so far against evaluations: median and quartiles over seeds, with the
    target ladder as dotted lines."""
    problems = list(bench.grouped)
    ncols = min(len(problems), 2)
    nrows = math.ceil(len(problems) / ncols)
    fig, axes = new_figure(ncols, nrows, width=5.2, height=3.6)
    for ax, problem in zip(axes.flat, problems, strict=False):
        budget = bench.budget(problem)
        x = np.arange(1, budget + 1)
        for i, name in enumerate(bench.optimizers):
            runs = bench.traced(problem, name)
            if not runs:
                continue
            q1, median, q3 = quartiles(_traces(runs, budget))
            style = optimizer_style(i)
            ax.plot(x, median, drawstyle="steps-post", label=name, lw=2, **style)
            if len(runs) >= MIN_BAND_SEEDS:
                ax.fill_between(
                    x, q1, q3, step="post", color=style["color"], alpha=0.15, linewidth=0
                )
        for target in bench.ladders[problem]:
            ax.axhline(target, color="grey", linewidth=0.6, linestyle=":")
        ax.set_xscale("log")
        ax.set_title(problem)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("best fitness so far")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    for ax in list(axes.flat)[len(problems) :]:
        ax.set_visible(False)
    return save_figure(fig, path)


def plot_critical_difference(result: FriedmanResult, path: Path, alpha: float) -> Path:
    """Demšar's diagram (scikit-posthocs): mean ranks, bars join optimisers the Conover
    post-hoc test (Holm) does not separate at α."""
    import pandas as pd
    import scikit_posthocs as sp

    fig, axes = new_figure(width=7.0, height=2.4)
    ax = axes[0, 0]
    sp.critical_difference_diagram(pd.Series(result.mean_ranks), result.posthoc, alpha=alpha, ax=ax)
    ax.set_title(f"mean rank over {result.blocks} blocks (1 = best)")
    return save_figure(fig, path)


# --- tables --------------------------------------------------------------------------------------


def _ert(value: float) -> str:
    if math.isnan(value):
        return DASH
    return "∞" if math.isinf(value) else f"{value:.1f}"


def _target(value: float) -> str:
    return f"{value:g}"


def ert_table(bench: Benchmark, problem: str) -> Table:
    """Optimisers x targets: ERT [95 % bootstrap CI]."""
    ladder = bench.ladders[problem]
    header = ["Optimiser", *(f"ERT to {_target(t)} [95 % CI]" for t in ladder)]
    rows = []
    for name in bench.optimizers:
        cells = {r.target: r for r in bench.targets if r.problem == problem and r.optimizer == name}
        if not cells:
            continue
        rows.append(
            [name]
            + [
                f"{_ert(cells[t].ert)} [{_ert(cells[t].ert_low)}, {_ert(cells[t].ert_high)}]"
                for t in ladder
            ]
        )
    return Table(header, rows)


def success_table(bench: Benchmark, problem: str) -> Table:
    """Optimisers x targets: successes / runs [95 % Clopper–Pearson interval of the rate]."""
    ladder = bench.ladders[problem]
    header = ["Optimiser", *(f"Reached {_target(t)} [95 % Clopper–Pearson]" for t in ladder)]
    rows = []
    for name in bench.optimizers:
        cells = {r.target: r for r in bench.targets if r.problem == problem and r.optimizer == name}
        if not cells:
            continue
        rows.append(
            [name]
            + [
                f"{cells[t].successes}/{cells[t].runs} "
                f"[{fmt_number(cells[t].rate_low, 2)}–{fmt_number(cells[t].rate_high, 2)}]"
                for t in ladder
            ]
        )
    return Table(header, rows)


def ecdf_table(bench: Benchmark) -> Table:
    """Per optimiser: triples, how many were solved within the budget, and the ECDF's area."""
    budget = max((bench.budget(p) for p in bench.grouped), default=1)
    rows = []
    for name in bench.optimizers:
        pooled = bench.pooled_runtimes(name)
        solved = int(np.isfinite(pooled).sum())
        rows.append(
            [
                name,
                str(pooled.size),
                f"{solved}/{pooled.size}",
                fmt_number(solved / pooled.size, 3) if pooled.size else DASH,
                fmt_number(ecdf_area(pooled, budget), 3),
            ]
        )
    header = [
        "Optimiser",
        "(problem, target, seed) triples",
        "Solved within budget",
        "Share solved",
        "Area under ECDF (log evaluations, 0–1)",
    ]
    return Table(header, rows)


def tests_table(bench: Benchmark) -> Table:
    rows = [
        [
            c.problem,
            c.a,
            c.b,
            str(c.n),
            fmt_number(c.median_difference, 4),
            fmt_number(c.statistic, 1),
            fmt_number(c.p, 4),
            fmt_number(c.p_holm, 4),
            "yes" if c.significant(bench.alpha) else "no",
            fmt_number(c.a12, 3),
            fmt_number(c.rank_biserial, 3),
            "±∞" if math.isinf(c.d_z) else fmt_number(c.d_z, 2),
        ]
        for c in bench.comparisons
    ]
    header = [
        "Problem",
        "A",
        "B",
        "Paired seeds",
        "Median A − B",
        "W",
        "p (two-sided)",
        "p (Holm)",
        f"significant at {bench.alpha}",
        "Vargha–Delaney A",
        "Rank-biserial r",
        "d_z",
    ]
    return Table(header, rows)


def posthoc_table(result: FriedmanResult) -> Table:
    names = result.names
    rows = [
        [a] + [DASH if a == b else fmt_number(float(result.posthoc.loc[a, b]), 4) for b in names]
        for a in names
    ]
    return Table(["Conover p (Holm, family)", *names], rows)


def power_table(bench: Benchmark) -> Table:
    """Per pair: the power of its Wilcoxon test against differences like the observed ones
    (resampled) at the family's planning level, and the seeds 80 % power would need."""
    rows = []
    for power in bench.powers:
        seeds = (
            DASH
            if math.isnan(power.seeds)
            else fmt_number(power.seeds, 0)
            if math.isfinite(power.seeds)
            else "> 400"
        )
        rows.append(
            [
                power.problem,
                power.a,
                power.b,
                str(power.n),
                fmt_number(power.level, 5),
                fmt_number(min_attainable_p(power.n), 5),
                fmt_number(power.power, 2),
                seeds,
            ]
        )
    header = [
        "Problem",
        "A",
        "B",
        "Paired seeds n",
        "α/m (family)",
        "Smallest attainable p (2/2ⁿ)",
        "Power at the observed differences (resampled)",
        f"Seeds for {PERCENT_POWER} power (not detected pairs)",
    ]
    return Table(header, rows)


def target_tests_table(bench: Benchmark, problem: str) -> Table:
    """Per discriminating target and pair: the exact McNemar test on success and the Wilcoxon
    test on censored runtimes, with the seeds on which each side did better."""
    rows = [
        [
            _target(t.target),
            t.a,
            t.b,
            "success (exact McNemar)" if t.test == "success" else "runtime (Wilcoxon, censored)",
            f"{t.a_better} / {t.b_better}",
            fmt_number(t.p, 4),
            fmt_number(t.p_holm, 4),
            "yes" if t.significant(bench.alpha) else "no",
        ]
        for t in bench.target_comparisons
        if t.problem == problem
    ]
    header = [
        "Target",
        "A",
        "B",
        "Test",
        "Seeds A better / B better",
        "p (two-sided)",
        "p (Holm, family)",
        f"significant at {bench.alpha}",
    ]
    return Table(header, rows)


def status_line(bench: Benchmark, problem: str) -> str:
    """Which targets of ``problem`` discriminate: a target every run reached inside the shared
    generation 1 tells the optimisers nothing apart."""
    statuses = [s for s in bench.statuses if s.problem == problem]
    if not statuses:
        return ""
    cells = [
        f"{_target(s.target)}: {s.first_generation_seeds}/{s.seeds}"
        + ("" if s.discriminating else " (non-discriminating)")
        for s in statuses
    ]
    return (
        "Seeds on which every optimiser reached each target inside the shared generation 1: "
        + ", ".join(cells)
        + "."
    )


def blocks(bench: Benchmark, figures: dict[str, Path]) -> list[Block]:
    """The benchmark section, verdict first."""
    out: list[Block] = [("h2", "Benchmark: verdict")]
    out += [("p", paragraph) for paragraph in bench.verdict.split("\n\n") if paragraph]
    described = "; ".join(
        f"**{problem}** ({', '.join(optimizers)}; targets "
        f"{', '.join(map(_target, bench.ladders[problem])) or 'none'}; "
        f"budget {bench.budget(problem)} evaluations)"
        for problem, optimizers in bench.grouped.items()
    )
    out.append(
        (
            "p",
            f"Problems: {described}. A run's runtime to target t is the number of evaluations "
            "until its best so far first reached t (cached duplicates count); ERT sums the "
            "evaluations every run spent until it reached t, or all it spent if it did not, "
            "over the number of runs that did. ERT intervals: 95 % percentile bootstrap over "
            f"runs ({RESAMPLES} resamples; a resample without success has ERT = ∞); "
            "success rates: 95 % Clopper–Pearson (exact binomial) intervals.",
        )
    )
    if bench.untraced:
        listed = ", ".join(f"`{run_id}`" for run_id in bench.untraced)
        out.append(("p", f"Without `evaluations.csv`, so out of the runtime statistics: {listed}."))
    for problem in bench.grouped:
        if not bench.ladders[problem] or not any(t.problem == problem for t in bench.targets):
            continue
        out += [
            ("h2", f"Fixed target: ERT on {problem}"),
            ("table", ert_table(bench, problem)),
            ("table", success_table(bench, problem)),
        ]
        line = status_line(bench, problem)
        if line:
            out.append(("p", line))
        if any(t.problem == problem for t in bench.target_comparisons):
            out += [
                (
                    "p",
                    "Fixed-target tests at the targets that discriminate, paired by seed: "
                    "success by the exact McNemar test (`scipy.stats.binomtest` on the "
                    "discordant seeds), runtimes by the two-sided Wilcoxon signed-rank test "
                    "with every unsolved run censored at the budget (set to budget + 1: tied "
                    "with each other, behind every solved run); p-values Holm-corrected in the "
                    "report's family.",
                ),
                ("table", target_tests_table(bench, problem)),
            ]
    if bench.targets:
        out += [
            ("h2", "Runtime ECDF over all problems and targets"),
            (
                "figure",
                Figure(
                    figures["runtime_ecdf"],
                    "Share of (problem, target, seed) triples whose runtime is at most the "
                    "evaluations on the x axis (log), per optimiser (COCO / IOHprofiler).",
                ),
            ),
            ("table", ecdf_table(bench)),
        ]
    out += [
        ("h2", "Anytime performance per problem"),
        (
            "figure",
            Figure(
                figures["anytime_problems"],
                "Best fitness so far against evaluations (log): median over seeds, band from "
                "the first to the third quartile; dotted lines are the targets.",
            ),
        ),
    ]
    if bench.comparisons:
        out += [
            ("h2", "Paired tests per problem (seeds as blocks)"),
            (
                "p",
                "Two-sided Wilcoxon signed-rank test (`scipy.stats.wilcoxon`, "
                f"`zero_method='{ZERO_METHOD}'`) on the ranked value (`{bench.key}`), paired "
                "by seed, p-values Holm-corrected in the report's family (the verdict names "
                "it); Vargha–Delaney A = P(A > B) + ½ P(A = B) "
                "(unpaired), matched-pairs rank-biserial r (+1: A better on every seed), "
                "d_z = mean / SD of the paired differences (descriptive; the power below does "
                "not assume a normal shift).",
            ),
            ("table", tests_table(bench)),
        ]
    if bench.friedman is not None:
        result = bench.friedman
        out += [
            ("h2", "Friedman test over all (problem, seed) blocks"),
            (
                "p",
                f"χ² = {result.statistic:.3f}, p = {result.p:.4f} over {result.blocks} blocks "
                f"and {len(result.names)} optimisers (`scipy.stats.friedmanchisquare`) on the "
                f"ranked value (`{bench.key}`); post-hoc: Conover–Friedman (`scikit_posthocs`), "
                "Holm-adjusted in the report's family.",
            ),
            ("table", posthoc_table(result)),
            (
                "figure",
                Figure(
                    figures["critical_difference"],
                    "Critical-difference diagram: mean ranks (1 = best); a bar joins "
                    f"optimisers the post-hoc test does not separate at α = {bench.alpha}.",
                ),
            ),
        ]
    if bench.powers:
        out += [
            ("h2", "Power of the design"),
            (
                "p",
                "Power of the test that runs, for each pair: designs of n seeds drawn with "
                "replacement from the pair's observed paired differences (1000 resamples, "
                "fixed seed), each tested by the two-sided Wilcoxon signed-rank test (exact "
                "with midranks and the zero split up to 50 seeds) at α/m, Holm's strictest "
                "level in the family; the share that rejects is the power against differences "
                f"like the observed ones, skew and bounds kept. Seeds for {PERCENT_POWER} "
                "power: the fewest n at which that share reaches it (400 resamples per n), "
                "for the pairs not detected.",
            ),
            ("table", power_table(bench)),
        ]
    return out
