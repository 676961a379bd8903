"""The benchmark section's tables, read from a :class:`~.benchmark_analysis.Benchmark`: ERT and
success per target, the runtime ECDF's summary, the paired and fixed-target tests, the post-hoc
p-values and the power of each pair's test.
"""

from __future__ import annotations

import math

import numpy as np

from gaitbench.analysis.benchmark_analysis import Benchmark
from gaitbench.analysis.document import DASH, Table, fmt_number
from gaitbench.analysis.power import PERCENT_POWER, min_attainable_p
from gaitbench.analysis.runtimes import ecdf_area
from gaitbench.analysis.significance import FriedmanResult


def _ert(value: float) -> str:
    if math.isnan(value):
        return DASH
    return "∞" if math.isinf(value) else f"{value:.1f}"


def target_label(value: float) -> str:
    """A target as the tables and the section name it."""
    return f"{value:g}"


def _per_target(bench: Benchmark, problem: str, title: str, cell) -> Table:
    """Optimisers x targets of ``problem``: a column ``title`` with each target, each cell
    ``cell`` of that optimiser's result at that target (optimisers without results left out)."""
    ladder = bench.ladders[problem]
    header = ["Optimiser", *(title.format(target_label(t)) for t in ladder)]
    rows = []
    for name in bench.optimizers:
        cells = {r.target: r for r in bench.targets if r.problem == problem and r.optimizer == name}
        if cells:
            rows.append([name, *(cell(cells[t]) for t in ladder)])
    return Table(header, rows)


def ert_table(bench: Benchmark, problem: str) -> Table:
    """Optimisers x targets: ERT [95 % bootstrap CI]."""
    return _per_target(
        bench,
        problem,
        "ERT to {} [95 % CI]",
        lambda r: f"{_ert(r.ert)} [{_ert(r.ert_low)}, {_ert(r.ert_high)}]",
    )


def success_table(bench: Benchmark, problem: str) -> Table:
    """Optimisers x targets: successes / runs [95 % Clopper–Pearson interval of the rate]."""
    return _per_target(
        bench,
        problem,
        "Reached {} [95 % Clopper–Pearson]",
        lambda r: (
            f"{r.successes}/{r.runs} [{fmt_number(r.rate_low, 2)}–{fmt_number(r.rate_high, 2)}]"
        ),
    )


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
            target_label(t.target),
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
