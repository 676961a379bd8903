"""The benchmark section as the report's blocks: the verdict first, then each table and figure
with the sentence that says how it was computed.
"""

from __future__ import annotations

from pathlib import Path

from gaitbench.analysis.benchmark_analysis import Benchmark
from gaitbench.analysis.benchmark_tables import (
    ecdf_table,
    ert_table,
    posthoc_table,
    power_table,
    success_table,
    target_label,
    target_tests_table,
    tests_table,
)
from gaitbench.analysis.document import Block, Figure
from gaitbench.analysis.power import PERCENT_POWER
from gaitbench.analysis.runtimes import RESAMPLES
from gaitbench.analysis.significance import ZERO_METHOD


def status_line(bench: Benchmark, problem: str) -> str:
    """Which targets of ``problem`` discriminate: a target every run reached inside the shared
    generation 1 tells the optimisers nothing apart."""
    statuses = [s for s in bench.statuses if s.problem == problem]
    if not statuses:
        return ""
    cells = [
        f"{target_label(s.target)}: {s.first_generation_seeds}/{s.seeds}"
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
        f"{', '.join(map(target_label, bench.ladders[problem])) or 'none'}; "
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
