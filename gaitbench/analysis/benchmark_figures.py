"""The benchmark section's figures: the runtime ECDF over all problems and targets, the anytime
curves per problem and the critical-difference diagram of the Friedman test.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gaitbench.analysis.benchmark_analysis import Benchmark
from gaitbench.analysis.figures import MIN_BAND_SEEDS, new_figure, optimizer_style, save_figure
from gaitbench.analysis.runs import ProblemRun
from gaitbench.analysis.significance import FriedmanResult
from gaitbench.analysis.stats import ecdf, quartiles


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
