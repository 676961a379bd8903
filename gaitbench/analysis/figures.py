"""The report's figures: Fig. 5, Fig. 6, anytime curves, the goal ECDF and the generation
distributions, drawn with pyplot-free matplotlib Figures (no GUI backend, no global state)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gaitbench.analysis.paper import PAPER_TABLE3, THRESHOLD, paper_key, uses_eq3
from gaitbench.analysis.runs import anytime_matrix, generation_fitness, metric_matrix
from gaitbench.analysis.stats import confidence_interval, curve_interval, ecdf
from gaitbench.results import schema

if TYPE_CHECKING:
    from gaitbench.analysis.data import ReportData

#: The four curves of Fig. 5 (:data:`gaitbench.results.schema.CURVES`), with their styles.
CURVES = {
    schema.MAX: ("max", "tab:green", "-"),
    schema.MEAN: ("average", "tab:blue", "--"),
    schema.MIN: ("min", "tab:red", ":"),
    schema.BEST: ("best so far", "black", "-"),
}


#: Confidence bands are drawn only from this many seeds: with 2, Eq. 4's t quantile (12.7)
#: makes a band that swamps the curves.
MIN_BAND_SEEDS = 3
#: One line style per optimiser beside its colour, so that overlapping lines stay apart.
LINE_STYLES = ("-", "--", "-.", ":")


def optimizer_style(i: int) -> dict[str, Any]:
    """The colour and line style of the ``i``-th optimiser in every comparison figure."""
    return {"color": f"C{i % 10}", "linestyle": LINE_STYLES[i % len(LINE_STYLES)]}


def new_figure(
    ncols: int = 1, nrows: int = 1, width: float = 6.4, height: float = 4.0, sharey: bool = False
):
    """A pyplot-free Figure: no GUI backend, no global state between figures."""
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(width * ncols, height * nrows), layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False, sharey=sharey)


def save_figure(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def draw_band(
    ax: Any,
    x: np.ndarray,
    mean: np.ndarray,
    half: np.ndarray,
    seeds: int,
    steps: bool = False,
    bounds: tuple[float, float] = (-math.inf, math.inf),
    **style: Any,
) -> None:
    """A mean curve with its CI band (from :data:`MIN_BAND_SEEDS` seeds), the band cut to
    ``bounds`` for a bounded quantity (a share, a distance in bound widths); ``steps`` holds
    each value until the next x (best so far)."""
    ax.plot(x, mean, drawstyle="steps-post" if steps else "default", **style)
    ok = np.isfinite(half) & (seeds >= MIN_BAND_SEEDS)
    if ok.any():
        ax.fill_between(
            x,
            np.clip(mean - np.where(ok, half, 0), *bounds),
            np.clip(mean + np.where(ok, half, 0), *bounds),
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
    fig, axes = new_figure(ncols, nrows, width=4.2, height=3.4, sharey=True)
    for ax, (name, records) in zip(axes.flat, groups.items(), strict=False):
        for key, (label, color, style) in CURVES.items():
            mean, half = curve_interval(metric_matrix(records, key))
            x = np.arange(1, mean.size + 1)
            lw = 4.0 if key == schema.BEST else 1.4
            # Best so far wide and light, beneath: the max often coincides with it.
            below = key == schema.BEST
            look = {
                "color": "0.7" if below else color,
                "linestyle": style,
                "zorder": 1 + (not below),
            }
            draw_band(ax, x, mean, half, len(records), linewidth=lw, label=label, **look)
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
    return save_figure(fig, path)


def plot_fig6(data: ReportData, path: Path, paper: bool = True) -> Path:
    """Fig. 6: the ranked value per optimiser, mean (a bar's top, y zoomed to the data, so that
    0.328 and 0.331 stay apart) with Eq. 4 error bars from 3 seeds, every seed as a dot and,
    when the ranking is not by it, as optimised as an open circle; the paper's crosses only on
    its protocol (``paper``)."""
    groups = data.groups()
    key = data.key
    fig, axes = new_figure(width=max(5.0, 1.1 * len(groups) + 2))
    ax = axes[0, 0]
    paper_shown = False
    for i, (name, records) in enumerate(groups.items()):
        finals = [r.metric(key) for r in records]
        mean, half = confidence_interval(finals)
        spread = np.full(len(finals), i) + np.linspace(-0.15, 0.15, len(finals))
        if key != schema.FINAL_BEST:
            ax.plot(
                spread,
                [r.metric(schema.FINAL_BEST) for r in records],
                "o",
                markerfacecolor="none",
                color="0.6",
                markersize=5,
                label=None if i else "as optimised",
            )
        ax.hlines(mean, i - 0.3, i + 0.3, color=f"C{i % 10}", linewidth=3)
        if np.isfinite(half) and len(records) >= MIN_BAND_SEEDS:
            ax.errorbar(i, mean, yerr=half, color="black", capsize=6)
        ax.plot(
            spread,
            finals,
            "o",
            color="black",
            markersize=3,
        )
        webots = paper_key(name) if paper else None
        if webots:
            ax.plot(
                i,
                PAPER_TABLE3[webots][0],
                "x",
                color="tab:red",
                markersize=10,
                mew=2,
                label=None if paper_shown else "paper (Webots)",
            )
            paper_shown = True
    ax.set_xticks(range(len(groups)), list(groups))
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_ylabel(f"{key} (line: mean)")
    ax.grid(axis="y", alpha=0.3)
    if paper_shown or key != schema.FINAL_BEST:
        ax.legend(fontsize="small")
    return save_figure(fig, path)


def plot_anytime(data: ReportData, path: Path) -> Path:
    """Best-so-far fitness against evaluations spent: fair across population sizes."""
    from matplotlib.ticker import MaxNLocator

    fig, axes = new_figure(width=7.0)
    ax = axes[0, 0]
    for i, (name, records) in enumerate(data.groups().items()):
        grid, matrix = anytime_matrix(records)
        if grid.size:
            mean, half = curve_interval(matrix)
            style = optimizer_style(i)
            draw_band(ax, grid, mean, half, len(records), steps=True, label=name, lw=2, **style)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("evaluations")
    ax.set_ylabel("best fitness so far")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    return save_figure(fig, path)


def _budget(data: ReportData) -> int:
    return int(max((r.metric(schema.EVALUATIONS_REQUESTED) for r in data.runs), default=0) or 0)


def plot_ecdf(data: ReportData, path: Path) -> Path | None:
    """ECDF over repetitions of the evaluations needed until a walk first reached 170 cm; None
    (the report says so in a sentence) when no run got there."""
    hits = {
        name: [schema.first_goal_evaluation(r.evaluations) for r in records]
        for name, records in data.groups().items()
    }
    if not np.isfinite([h for values in hits.values() for h in values]).any():
        return None
    grid = np.arange(0, _budget(data) + 1)
    fig, axes = new_figure(width=7.0)
    ax = axes[0, 0]
    for i, (name, values) in enumerate(hits.items()):
        ax.step(grid, ecdf(values, grid), where="post", label=name, lw=2, **optimizer_style(i))
    ax.set_xlabel("evaluations")
    ax.set_ylabel("share of repetitions that reached 170 cm")
    ax.set_ylim(-0.03, 1.03)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    return save_figure(fig, path)


def plot_distributions(data: ReportData, path: Path) -> Path:
    """Generation-1 fitness (the shared initial spread) beside the last generation's."""
    groups = data.groups()
    fig, axes = new_figure(width=max(6.0, 1.4 * len(groups) + 2))
    ax = axes[0, 0]
    for i, records in enumerate(groups.values()):
        for offset, last, color in ((-0.2, False, "tab:grey"), (0.2, True, "tab:blue")):
            values = generation_fitness(records, last)
            if values.size:
                box = ax.boxplot([values], positions=[i + offset], widths=0.35, patch_artist=True)
                box["boxes"][0].set_facecolor(color)
    ax.set_xticks(range(len(groups)), list(groups))
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_ylabel("fitness of the chromosomes evaluated")
    ax.set_title("grey: generation 1 (initial population), blue: last generation")
    ax.grid(axis="y", alpha=0.3)
    return save_figure(fig, path)
