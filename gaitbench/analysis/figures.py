"""The report's figures: Fig. 5, Fig. 6, anytime curves, the goal ECDF and the generation
distributions, drawn with pyplot-free matplotlib Figures (no GUI backend, no global state)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gaitbench.analysis.paper import PAPER_TABLE3, THRESHOLD, paper_key, uses_eq3
from gaitbench.analysis.stats import (
    _anytime_matrix,
    _generation_fitness,
    _matrix,
    confidence_interval,
    curve_interval,
    ecdf,
    first_goal_evaluation,
)
from gaitbench.results import schema

if TYPE_CHECKING:
    from gaitbench.analysis.report import ReportData

#: The four curves of Fig. 5 (:data:`gaitbench.results.schema.CURVES`), with their styles.
CURVES = {
    schema.MAX: ("max", "tab:green", "-"),
    schema.MEAN: ("average", "tab:blue", "--"),
    schema.MIN: ("min", "tab:red", ":"),
    schema.BEST: ("best so far", "black", "-"),
}


def _new_figure(
    ncols: int = 1, nrows: int = 1, width: float = 6.4, height: float = 4.0, sharey: bool = False
):
    """A pyplot-free Figure: no GUI backend, no global state between figures."""
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(width * ncols, height * nrows), layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False, sharey=sharey)


def _save(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def _band(
    ax: Any, x: np.ndarray, mean: np.ndarray, half: np.ndarray, steps: bool = False, **style: Any
) -> None:
    """A mean curve with its CI band; ``steps`` holds each value until the next x (best so far)."""
    ax.plot(x, mean, drawstyle="steps-post" if steps else "default", **style)
    ok = np.isfinite(half)
    if ok.any():
        ax.fill_between(
            x,
            mean - np.where(ok, half, 0),
            mean + np.where(ok, half, 0),
            where=ok,
            color=style.get("color"),
            alpha=0.15,
            linewidth=0,
            step="post" if steps else None,
        )


def plot_fig5(data: ReportData, path: Path) -> Path:
    """Fig. 5: max, min, average and best fitness per generation, mean over repetitions ± CI."""
    from matplotlib.ticker import MaxNLocator

    groups = data.groups()
    ncols = min(len(groups), 4)
    nrows = math.ceil(len(groups) / ncols)
    fig, axes = _new_figure(ncols, nrows, width=4.2, height=3.4, sharey=True)
    for ax, (name, records) in zip(axes.flat, groups.items(), strict=False):
        for key, (label, color, style) in CURVES.items():
            mean, half = curve_interval(_matrix(records, key))
            x = np.arange(1, mean.size + 1)
            lw = 2.2 if key == schema.BEST else 1.3
            _band(ax, x, mean, half, color=color, linestyle=style, linewidth=lw, label=label)
        if uses_eq3([r.fitness for r in data.runs]):
            ax.axhline(THRESHOLD, color="grey", linewidth=0.8, linestyle="-.")
        ax.set_title(f"{name} (n = {len(records)})")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("generation")
        ax.set_ylabel("fitness")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(groups) :]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize="small")
    return _save(fig, path)


def plot_fig6(data: ReportData, path: Path) -> Path:
    """Fig. 6: final best fitness per optimiser, mean with Eq. 4 error bars, every seed as a dot."""
    groups = data.groups()
    fig, axes = _new_figure(width=max(5.0, 1.1 * len(groups) + 2))
    ax = axes[0, 0]
    paper_shown = False
    for i, (name, records) in enumerate(groups.items()):
        finals = [r.metric(schema.FINAL_BEST) for r in records]
        mean, half = confidence_interval(finals)
        ax.bar(i, mean, color="tab:blue", alpha=0.6)
        if np.isfinite(half):
            ax.errorbar(i, mean, yerr=half, color="black", capsize=6)
        ax.plot(
            np.full(len(finals), i) + np.linspace(-0.15, 0.15, len(finals)),
            finals,
            "o",
            color="black",
            markersize=3,
        )
        key = paper_key(name)
        if key:
            ax.plot(
                i,
                PAPER_TABLE3[key][0],
                "x",
                color="tab:red",
                markersize=10,
                mew=2,
                label=None if paper_shown else "paper (Webots)",
            )
            paper_shown = True
    ax.set_xticks(range(len(groups)), list(groups))
    ax.set_ylabel("best fitness")
    ax.grid(axis="y", alpha=0.3)
    if paper_shown:
        ax.legend(fontsize="small")
    return _save(fig, path)


def plot_anytime(data: ReportData, path: Path) -> Path:
    """Best-so-far fitness against evaluations spent: fair across population sizes."""
    fig, axes = _new_figure(width=7.0)
    ax = axes[0, 0]
    for i, (name, records) in enumerate(data.groups().items()):
        grid, matrix = _anytime_matrix(records)
        if grid.size:
            mean, half = curve_interval(matrix)
            _band(ax, grid, mean, half, color=f"C{i}", label=name, steps=True)
    ax.set_xlabel("evaluations")
    ax.set_ylabel("best fitness so far")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    return _save(fig, path)


def _budget(data: ReportData) -> int:
    return int(max((r.metric(schema.EVALUATIONS_REQUESTED) for r in data.runs), default=0) or 0)


def plot_ecdf(data: ReportData, path: Path) -> Path:
    """ECDF over repetitions of the evaluations needed until a walk first reached 170 cm."""
    grid = np.arange(0, _budget(data) + 1)
    fig, axes = _new_figure(width=7.0)
    ax = axes[0, 0]
    for i, (name, records) in enumerate(data.groups().items()):
        hits = [first_goal_evaluation(r.evaluations) for r in records]
        ax.step(grid, ecdf(hits, grid), where="post", color=f"C{i}", label=name)
    ax.set_xlabel("evaluations")
    ax.set_ylabel("share of repetitions that reached 170 cm")
    ax.set_ylim(-0.03, 1.03)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    return _save(fig, path)


def plot_distributions(data: ReportData, path: Path) -> Path:
    """Generation-1 fitness (the shared initial spread) beside the last generation's."""
    groups = data.groups()
    fig, axes = _new_figure(width=max(6.0, 1.4 * len(groups) + 2))
    ax = axes[0, 0]
    for i, records in enumerate(groups.values()):
        for offset, last, color in ((-0.2, False, "tab:grey"), (0.2, True, "tab:blue")):
            values = _generation_fitness(records, last)
            if values.size:
                box = ax.boxplot([values], positions=[i + offset], widths=0.35, patch_artist=True)
                box["boxes"][0].set_facecolor(color)
    ax.set_xticks(range(len(groups)), list(groups))
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_ylabel("fitness of the chromosomes evaluated")
    ax.set_title("grey: generation 1 (initial population), blue: last generation")
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, path)
