"""The comparison report: Table 3, Fig. 5 and Fig. 6 of Salehi et al. (2018), and what they omit.

``python -m gaitbench report <parent run id | experiment name>`` reads a sweep back from
MLflow only (search_runs, get_metric_history, download_artifacts), so a report can be made on
any machine that reaches the store. Child runs are grouped by their ``optimizer`` tag and their
seeds are the repetitions. Every statistic is a plain function, testable on hand-worked numbers;
:func:`collect` gathers the data and :func:`write_report` renders it, so each half runs alone.
See docs/report.md.
"""

from __future__ import annotations

import argparse
import base64
import csv
import html
import math
import re
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: Table 3 of the paper (Webots, 20 chromosomes x 10 generations, 5 repetitions):
#: best fitness averaged over repetitions, and the minimum generation reaching 0.6.
PAPER_TABLE3: dict[str, tuple[float, int | None]] = {
    "ga1": (0.353547, None),
    "ga2": (0.501157, 10),
    "ga3": (0.487875, None),
    "ga4": (0.832135, 8),
}
PAPER_POP_SIZE, PAPER_GENERATIONS = 20, 10
#: Table 3's last column: the first generation whose mean best-so-far fitness reaches this.
THRESHOLD = 0.6
ALPHA = 0.05
#: The four curves of Fig. 5 (per-generation metrics the tracker logs), with their styles.
CURVES = {
    "max_fitness": ("max", "tab:green", "-"),
    "mean_fitness": ("average", "tab:blue", "--"),
    "min_fitness": ("min", "tab:red", ":"),
    "best_fitness": ("best so far", "black", "-"),
}
ANYTIME = "best_fitness_by_evaluations"
#: Where the report goes inside the reported run's artifacts.
ARTIFACT_PATH = "report"
DASH = "–"


class ReportError(Exception):
    """A user error (unknown run, empty sweep, missing store): one line, exit status 2."""


# --- statistics -------------------------------------------------------------------------------


def confidence_interval(values: Sequence[float], alpha: float = ALPHA) -> tuple[float, float]:
    """Mean and half-width of the paper's Eq. 4 interval: ``X ± q · σ/√n``.

    ``q`` is Student's t quantile ``t(1 - α/2, n - 1)`` for n < 30 and the normal quantile
    ``z(1 - α/2)`` otherwise, exactly as Eq. 4 switches; σ is the sample standard deviation
    (ddof = 1). With fewer than two values there is no spread to estimate: the half-width is NaN.
    """
    from scipy import stats

    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = x.size
    if n == 0:
        return math.nan, math.nan
    mean = float(x.mean())
    if n < 2:
        return mean, math.nan
    quantile = stats.t.ppf(1 - alpha / 2, n - 1) if n < 30 else stats.norm.ppf(1 - alpha / 2)
    return mean, float(quantile * x.std(ddof=1) / math.sqrt(n))


def curve_interval(matrix: np.ndarray, alpha: float = ALPHA) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 4 column by column: rows are repetitions, columns generations (or evaluations)."""
    pairs = [confidence_interval(column, alpha) for column in np.asarray(matrix, float).T]
    if not pairs:
        return np.zeros(0), np.zeros(0)
    mean, half = zip(*pairs, strict=True)
    return np.array(mean), np.array(half)


def median_iqr(values: Sequence[float]) -> tuple[float, float, float]:
    """Median, first and third quartile: robust companions to Eq. 4's mean for skewed runs."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    q1, median, q3 = np.percentile(x, [25, 50, 75])
    return float(median), float(q1), float(q3)


def first_generation_reaching(
    mean_curve: Sequence[float], threshold: float = THRESHOLD
) -> int | None:
    """The first generation (1-based) whose value is at least ``threshold``; None if never."""
    for generation, value in enumerate(mean_curve, start=1):
        if np.isfinite(value) and value >= threshold:
            return generation
    return None


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values, in the input order (NaN stays NaN, not counted).

    Sorted ascending, the i-th smallest of m p-values becomes ``max_{j<=i} min(1, (m-j+1) p_j)``;
    rejecting where the adjusted value is below α controls the family-wise error rate.
    """
    p = np.asarray(pvalues, dtype=float)
    adjusted = np.full(p.shape, math.nan)
    valid = np.flatnonzero(np.isfinite(p))
    m = valid.size
    running = 0.0
    for rank, index in enumerate(valid[np.argsort(p[valid], kind="stable")]):
        running = max(running, min(1.0, (m - rank) * p[index]))
        adjusted[index] = running
    return adjusted


def vargha_delaney_a(a: Sequence[float], b: Sequence[float]) -> float:
    """P(A > B) + ½ P(A = B) over all pairs: 0.5 is no effect, 1.0 means A always wins."""
    x = np.asarray(a, dtype=float)[:, None]
    y = np.asarray(b, dtype=float)[None, :]
    if x.size == 0 or y.size == 0:
        return math.nan
    return float(((x > y).sum() + 0.5 * (x == y).sum()) / (x.size * y.size))


@dataclass
class Comparison:
    """One pair of optimisers compared on final best fitness."""

    a: str
    b: str
    u: float
    p: float
    p_holm: float
    effect: float


def pairwise_tests(samples: dict[str, Sequence[float]]) -> list[Comparison]:
    """Two-sided Mann–Whitney U for every pair, Holm-corrected over the family of pairs."""
    from scipy import stats

    names = list(samples)
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
    raw = []
    for a, b in pairs:
        x, y = np.asarray(samples[a], float), np.asarray(samples[b], float)
        if x.size and y.size:
            result = stats.mannwhitneyu(x, y, alternative="two-sided")
            raw.append((float(result.statistic), float(result.pvalue)))
        else:
            raw.append((math.nan, math.nan))
    adjusted = holm([p for _, p in raw])
    return [
        Comparison(a, b, u, p, float(p_adj), vargha_delaney_a(samples[a], samples[b]))
        for (a, b), (u, p), p_adj in zip(pairs, raw, adjusted, strict=True)
    ]


def first_goal_evaluation(rows: Sequence[dict]) -> float:
    """Evaluations spent (cached ones included: they use budget) until a walk first reached
    the goal; infinity if none did."""
    for row in sorted(rows, key=lambda r: r["chromosome_id"]):
        if row["termination"] == "goal":
            return float(row["chromosome_id"] + 1)
    return math.inf


def ecdf(first_hits: Sequence[float], grid: Sequence[float]) -> np.ndarray:
    """Share of repetitions that had reached the target within each budget of ``grid``."""
    hits = np.asarray(first_hits, dtype=float)
    if hits.size == 0:
        return np.zeros(len(grid))
    return np.array([(hits <= budget).mean() for budget in grid])


def step_values(steps: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A best-so-far series read at ``grid``: the last value logged at or before each point."""
    order = np.argsort(steps)
    steps, values = np.asarray(steps)[order], np.asarray(values)[order]
    index = np.searchsorted(steps, grid, side="right") - 1
    return np.where(index >= 0, values[np.clip(index, 0, None)], math.nan)


# --- data from MLflow ----------------------------------------------------------------------------

_FLOAT_COLUMNS = (
    "fitness",
    "distance",
    "lateral_drift",
    "sim_seconds",
    "wall_seconds",
    "goal_time",
    "fall_time",
    "tracking_rms",
    "speed",
)


@dataclass
class RunRecord:
    """One job run, as read back from MLflow."""

    run_id: str
    optimizer: str
    seed: str
    fitness: str
    sim: str
    pop_size: str
    generations: str
    commit: str
    final: dict[str, float]
    #: Per-generation metric -> values, index 0 = generation 1.
    curves: dict[str, np.ndarray]
    #: best_fitness_by_evaluations as (evaluations, value) arrays.
    anytime: tuple[np.ndarray, np.ndarray]
    #: Rows of evaluations.csv with numbers parsed; empty if the artifact is missing.
    evaluations: list[dict]
    start_ms: int
    end_ms: int | None
    #: The run's params (its flattened config) and tags, for what the fields above omit
    #: (``problem.*``, ``budget.*``: gaitbench.analysis.runs).
    params: dict[str, str] = field(default_factory=dict)
    tags: dict[str, str] = field(default_factory=dict)
    #: The run's lineage.parquet (gaitbench.lineage.LineageTable); None if it logged none.
    lineage: Any = None

    def metric(self, key: str) -> float:
        return float(self.final.get(key, math.nan))


@dataclass
class ReportData:
    """Everything the report shows, gathered once from MLflow."""

    target: str
    tracking_uri: str
    experiment_id: str
    #: The run the report is logged back to (the sweep's parent), or None.
    parent_id: str | None
    runs: list[RunRecord]
    #: (run id, status) of job runs left out because they did not finish.
    skipped: list[tuple[str, str]] = field(default_factory=list)
    #: Wall time of the whole sweep (s): parent start to end, or first child start to last end.
    sweep_seconds: float = math.nan

    def groups(self) -> dict[str, list[RunRecord]]:
        """Runs by optimiser: the paper's GA-1..GA-4 first, then the rest alphabetically."""
        groups: dict[str, list[RunRecord]] = {}
        for record in self.runs:
            groups.setdefault(record.optimizer, []).append(record)
        for records in groups.values():
            records.sort(key=lambda r: (not r.seed.lstrip("-").isdigit(), _int_or(r.seed), r.seed))
        return dict(sorted(groups.items(), key=lambda item: (_paper_key(item[0]) is None, item[0])))


def _int_or(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        return 0


def _paper_key(label: str) -> str | None:
    """``ga4``, ``GA-4`` and ``ga_4`` all name the paper's GA-4."""
    key = re.sub(r"[-_ ]", "", label.lower())
    return key if key in PAPER_TABLE3 else None


def _all_runs(client: Any, experiment_id: str, filter_string: str = "") -> list:
    runs, token = [], None
    while True:
        page = client.search_runs([experiment_id], filter_string, page_token=token)
        runs.extend(page)
        token = page.token
        if not token:
            return runs


def _history(client: Any, run_id: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, values) of a metric, one value per step (the latest logged, as after a resume)."""
    latest: dict[int, tuple[int, float]] = {}
    for metric in client.get_metric_history(run_id, key):
        if metric.step not in latest or metric.timestamp >= latest[metric.step][0]:
            latest[metric.step] = (metric.timestamp, metric.value)
    steps = np.array(sorted(latest), dtype=float)
    return steps, np.array([latest[int(s)][1] for s in steps], dtype=float)


def _parse_row(row: dict) -> dict:
    parsed = dict(row)
    for key in _FLOAT_COLUMNS:
        text = row.get(key, "")
        parsed[key] = float(text) if text not in ("", "None", None) else math.nan
    parsed["generation"] = int(row.get("generation") or -1)
    parsed["chromosome_id"] = int(row.get("chromosome_id") or -1)
    return parsed


def _evaluation_rows(client: Any, run_id: str) -> list[dict]:
    from mlflow.exceptions import MlflowException

    with tempfile.TemporaryDirectory() as folder:
        try:
            path = client.download_artifacts(run_id, "evaluations.csv", folder)
        except (MlflowException, OSError):
            return []
        with open(path, newline="") as handle:
            return [_parse_row(row) for row in csv.DictReader(handle)]


def _record(client: Any, run: Any) -> RunRecord:
    from gaitbench.analysis import lineage as lineage_section

    run_id, tags, params = run.info.run_id, run.data.tags, run.data.params
    curves = {}
    for key in CURVES:
        steps, values = _history(client, run_id, key)
        keep = steps >= 1
        curve = np.full(int(steps.max()) if keep.any() else 0, math.nan)
        curve[steps[keep].astype(int) - 1] = values[keep]
        curves[key] = curve
    return RunRecord(
        run_id=run_id,
        optimizer=tags.get("optimizer", "?"),
        seed=tags.get("seed", params.get("seed", "?")),
        fitness=tags.get("fitness", "?"),
        sim=tags.get("sim", "?"),
        pop_size=params.get("optimizer.pop_size", "?"),
        generations=str(max((c.size for c in curves.values()), default=0)),
        commit=tags.get("git.commit", "?"),
        final=dict(run.data.metrics),
        curves=curves,
        anytime=_history(client, run_id, ANYTIME),
        evaluations=_evaluation_rows(client, run_id),
        start_ms=run.info.start_time,
        end_ms=run.info.end_time,
        params=dict(params),
        tags=dict(tags),
        lineage=lineage_section.download(client, run_id),
    )


def _span_seconds(start_ms: Sequence[int], end_ms: Sequence[int | None]) -> float:
    ends = [e for e in end_ms if e]
    return (max(ends) - min(start_ms)) / 1000 if ends and start_ms else math.nan


def _find(client: Any, target: str) -> tuple[str, Any | None, list]:
    """(experiment id, run to log the report to, job runs) for a run id or an experiment name."""
    from mlflow.exceptions import MlflowException

    try:
        run = client.get_run(target)
    except MlflowException:
        run = None
    if run is not None:
        experiment = run.info.experiment_id
        children = _all_runs(client, experiment, f"tags.mlflow.parentRunId = '{target}'")
        if not children and "optimizer" not in run.data.tags:
            raise ReportError(f"run {target} has no child runs and is not a gaitbench job run")
        return experiment, run, children or [run]
    try:
        found = client.get_experiment_by_name(target)
    except MlflowException:
        found = None
    if found is None:
        raise ReportError(f"{target!r} is neither a run id nor an experiment name in this store")
    runs = _all_runs(client, found.experiment_id)
    top = [
        r for r in runs if "mlflow.parentRunId" not in r.data.tags and "optimizer" in r.data.tags
    ]
    if not top:
        parents = [r.info.run_id for r in runs if "gaitbench.sweep_dir" in r.data.tags]
        hint = f"; its sweeps' parent runs: {', '.join(parents)}" if parents else ""
        raise ReportError(f"experiment {target!r} has no top-level job runs to report{hint}")
    return found.experiment_id, None, top


def collect(client: Any, target: str, tracking_uri: str = "") -> ReportData:
    """Read a sweep back from MLflow.

    ``target`` is a parent run id (its children are the jobs; the report is logged back to it),
    a run id without children (reported alone, and logged to it), or an experiment name (its
    top-level job runs, i.e. runs made outside a multirun; nothing is logged back, because no
    single run owns the comparison). Only FINISHED job runs are reported; others are listed.
    """
    experiment, parent, runs = _find(client, target)
    finished = [r for r in runs if r.info.status == "FINISHED"]
    skipped = [(r.info.run_id, r.info.status) for r in runs if r.info.status != "FINISHED"]
    if not finished:
        raise ReportError(f"{target!r}: none of its {len(runs)} job runs has finished")
    if parent is not None and parent.info.run_id not in {r.info.run_id for r in runs}:
        sweep = _span_seconds(
            [parent.info.start_time],
            [parent.info.end_time or max(r.info.end_time or 0 for r in runs)],
        )
    else:
        sweep = _span_seconds([r.info.start_time for r in runs], [r.info.end_time for r in runs])
    return ReportData(
        target=target,
        tracking_uri=tracking_uri,
        experiment_id=experiment,
        parent_id=parent.info.run_id if parent is not None else None,
        runs=[_record(client, r) for r in finished],
        skipped=skipped,
        sweep_seconds=sweep,
    )


# --- per-optimiser summaries ---------------------------------------------------------------------


def _matrix(records: Sequence[RunRecord], key: str) -> np.ndarray:
    """Repetitions x generations, cut to the shortest repetition so every column is complete."""
    curves = [r.curves.get(key, np.zeros(0)) for r in records]
    length = min((c.size for c in curves), default=0)
    return np.array([c[:length] for c in curves]).reshape(len(curves), length)


def _distinct(values: Sequence[str]) -> str:
    return ", ".join(dict.fromkeys(values))


@dataclass
class Table3Row:
    """One optimiser's line of Table 3, with the robust and the paper's numbers beside it."""

    optimizer: str
    pop_size: str
    generations: str
    repetitions: int
    mean: float
    half_width: float
    median: float
    q1: float
    q3: float
    reaching: int | None
    paper: tuple[float, int | None] | None
    #: The other reading of "converging to 0.6": the first generation whose mean best-so-far
    #: reaches 0.6 x the best mean final fitness over the compared optimisers.
    reaching_share: int | None = None


def table3(data: ReportData, threshold: float = THRESHOLD) -> list[Table3Row]:
    """Table 3 from the runs: final best fitness over repetitions, and when the mean curve
    (best-so-far, averaged over repetitions) first reaches ``threshold``, and
    ``threshold`` x the best mean final fitness (the reading that reproduces the paper's column).
    """
    rows, mean_curves = [], []
    for name, records in data.groups().items():
        finals = [r.metric("final_best_fitness") for r in records]
        mean, half = confidence_interval(finals)
        median, q1, q3 = median_iqr(finals)
        mean_curve, _ = curve_interval(_matrix(records, "best_fitness"))
        mean_curves.append(mean_curve)
        key = _paper_key(name)
        rows.append(
            Table3Row(
                optimizer=name,
                pop_size=_distinct([r.pop_size for r in records]),
                generations=_distinct([r.generations for r in records]),
                repetitions=len(records),
                mean=mean,
                half_width=half,
                median=median,
                q1=q1,
                q3=q3,
                reaching=first_generation_reaching(mean_curve, threshold),
                paper=PAPER_TABLE3[key] if key else None,
            )
        )
    level = relative_threshold(rows, threshold)
    for row, mean_curve in zip(rows, mean_curves, strict=True):
        row.reaching_share = first_generation_reaching(mean_curve, level)
    return rows


def relative_threshold(rows: Sequence[Table3Row], share: float = THRESHOLD) -> float:
    """``share`` x the best mean final fitness over the rows (NaN without any)."""
    means = [row.mean for row in rows if np.isfinite(row.mean)]
    return share * max(means) if means else math.nan


# --- rendering -------------------------------------------------------------------------------


@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]


@dataclass
class Figure:
    path: Path
    caption: str


Block = tuple[str, Any]


def _fmt(value: float | None, digits: int = 6) -> str:
    if value is None or not np.isfinite(value):
        return DASH
    return f"{value:.{digits}f}"


def _pm(mean: float, half: float, digits: int = 3) -> str:
    if not np.isfinite(half):
        return _fmt(mean, digits)
    return f"{_fmt(mean, digits)} ± {_fmt(half, digits)}"


def _seconds(value: float) -> str:
    if not np.isfinite(value):
        return DASH
    hours, rest = divmod(value, 3600)
    return f"{value:.1f} s ({int(hours)} h {rest / 60:.1f} min)" if hours else f"{value:.1f} s"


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


def _uses_eq3(data: ReportData) -> bool:
    return all(r.fitness.startswith("salehi2018") for r in data.runs)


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
            lw = 2.2 if key == "best_fitness" else 1.3
            _band(ax, x, mean, half, color=color, linestyle=style, linewidth=lw, label=label)
        if _uses_eq3(data):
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
        finals = [r.metric("final_best_fitness") for r in records]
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
        key = _paper_key(name)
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


def _anytime_matrix(records: Sequence[RunRecord]) -> tuple[np.ndarray, np.ndarray]:
    """Best so far on the union of the repetitions' evaluation counts (step-wise held)."""
    grid = np.unique(np.concatenate([r.anytime[0] for r in records] or [np.zeros(0)]))
    return grid, np.array([step_values(*r.anytime, grid) for r in records])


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
    return int(max((r.metric("evaluations_requested") for r in data.runs), default=0) or 0)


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


def _generation_fitness(records: Sequence[RunRecord], last: bool) -> np.ndarray:
    """Fitness of every chromosome evaluated in generation 1 (or each run's last), pooled."""
    pooled = []
    for record in records:
        if not record.evaluations:
            continue
        generations = [row["generation"] for row in record.evaluations]
        wanted = max(generations) if last else 1
        pooled += [row["fitness"] for row in record.evaluations if row["generation"] == wanted]
    return np.array(pooled, dtype=float)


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


def _table3_block(data: ReportData) -> Table:
    rows = table3(data)
    header = [
        "Optimiser",
        "Chromosomes",
        "Generations",
        "Repetitions",
        "Best fitness (mean)",
        "95 % CI half-width (Eq. 4)",
        "95 % CI",
        "Median",
        "IQR (Q1–Q3)",
        f"Min. generation reaching {THRESHOLD}",
        f"Min. generation reaching {THRESHOLD} × best mean (= {_fmt(relative_threshold(rows), 3)})",
        "Paper best fitness (Webots)",
        f"Paper min. generation reaching {THRESHOLD} (Webots)",
    ]
    cells = []
    for row in rows:
        interval = (
            f"[{_fmt(row.mean - row.half_width)}, {_fmt(row.mean + row.half_width)}]"
            if np.isfinite(row.half_width)
            else DASH
        )
        paper_fitness, paper_generation = row.paper if row.paper else (None, None)
        cells.append(
            [
                row.optimizer,
                row.pop_size,
                row.generations,
                str(row.repetitions),
                _fmt(row.mean),
                _fmt(row.half_width),
                interval,
                _fmt(row.median),
                f"{_fmt(row.q1)}–{_fmt(row.q3)}",
                str(row.reaching) if row.reaching else DASH,
                str(row.reaching_share) if row.reaching_share else DASH,
                _fmt(paper_fitness) if row.paper else "n/a",
                (str(paper_generation) if paper_generation else DASH) if row.paper else "n/a",
            ]
        )
    return Table(header, cells)


def _goal_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        hits = np.array([first_goal_evaluation(r.evaluations) for r in records])
        reached = np.isfinite(hits)
        rows.append(
            [
                name,
                f"{int(reached.sum())}/{len(records)}",
                _fmt(float(np.median(hits[reached])), 1) if reached.any() else DASH,
                _fmt(float(hits[reached].min()), 0) if reached.any() else DASH,
            ]
        )
    header = [
        "Optimiser",
        "Repetitions reaching 170 cm",
        "Median evaluations to first goal",
        "Fewest evaluations",
    ]
    return Table(header, rows)


def _tests_table(data: ReportData) -> Table:
    samples = {
        name: [r.metric("final_best_fitness") for r in records]
        for name, records in data.groups().items()
    }
    rows = [
        [
            c.a,
            c.b,
            _fmt(c.u, 1),
            _fmt(c.p, 4),
            _fmt(c.p_holm, 4),
            "yes" if np.isfinite(c.p_holm) and c.p_holm < ALPHA else "no",
            _fmt(c.effect, 3),
        ]
        for c in pairwise_tests(samples)
    ]
    header = [
        "A",
        "B",
        "U",
        "p (two-sided)",
        "p (Holm)",
        f"significant at {ALPHA}",
        "Vargha–Delaney A (A beats B)",
    ]
    return Table(header, rows)


def _distribution_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        first, last = _generation_fitness(records, False), _generation_fitness(records, True)
        goals = [
            sum(row["termination"] == "goal" for row in r.evaluations if row["generation"] == 1)
            for r in records
        ]
        rows.append(
            [
                name,
                str(first.size),
                _fmt(float(np.median(first)), 3) if first.size else DASH,
                _fmt(float(first.max()), 3) if first.size else DASH,
                f"{sum(goals)}/{first.size}" if first.size else DASH,
                str(last.size),
                _fmt(float(np.median(last)), 3) if last.size else DASH,
                _fmt(float(last.max()), 3) if last.size else DASH,
            ]
        )
    header = [
        "Optimiser",
        "Gen. 1 evaluations",
        "Gen. 1 median",
        "Gen. 1 max",
        "Gen. 1 reaching 170 cm",
        "Last gen. evaluations",
        "Last gen. median",
        "Last gen. max",
    ]
    return Table(header, rows)


def _best_gait_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        best = max(records, key=lambda r: r.metric("final_best_fitness"))
        distance = confidence_interval([r.metric("best_distance") for r in records])
        speed = confidence_interval([r.metric("best_speed") for r in records])
        rows.append(
            [
                name,
                best.seed,
                _fmt(best.metric("final_best_fitness")),
                _fmt(best.metric("best_distance"), 3),
                _fmt(best.metric("best_speed"), 3),
                _fmt(best.metric("best_lateral_drift"), 3),
                _fmt(best.metric("best_goal_time"), 2),
                _pm(*distance),
                _pm(*speed),
            ]
        )
    header = [
        "Optimiser",
        "Best seed",
        "Fitness",
        "Distance (m)",
        "Speed (m/s)",
        "Lateral drift (m)",
        "Time to 170 cm (s)",
        "Distance over seeds (m, mean ± CI)",
        "Speed over seeds (m/s, mean ± CI)",
    ]
    return Table(header, rows)


def _speed_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        speeds = [r.metric("best_speed") for r in records]
        fastest = max(records, key=lambda r: r.metric("best_speed"))
        rows.append(
            [
                name,
                _fmt(fastest.metric("best_speed"), 3),
                fastest.seed,
                _fmt(fastest.metric("best_distance"), 3),
                _pm(*confidence_interval(speeds)),
            ]
        )
    return Table(
        [
            "Optimiser",
            "Best walking speed (m/s)",
            "Seed",
            "Distance (m)",
            "Speed over seeds (m/s, mean ± CI)",
        ],
        rows,
    )


def _other_simulator(record: RunRecord) -> str | None:
    """The simulator a run's best gait was cross-checked in (``gaitbench crosscheck``), if any."""
    for key in record.final:
        if key.startswith("crosscheck_") and key.endswith("_fitness"):
            sim = key[len("crosscheck_") : -len("_fitness")]
            if sim != record.sim:
                return sim
    return None


def _crosscheck_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        checked = [(r, _other_simulator(r)) for r in records]
        checked = [(r, sim) for r, sim in checked if sim]
        if not checked:
            rows.append([name, f"0/{len(records)}", "–", "–", "–", "–", "–"])
            continue
        own = [r.metric(f"crosscheck_{r.sim}_fitness") for r, _ in checked]
        other = [r.metric(f"crosscheck_{sim}_fitness") for r, sim in checked]
        stays_up = sum(r.metric(f"crosscheck_{sim}_fell") == 0 for r, sim in checked)
        rows.append(
            [
                name,
                f"{len(checked)}/{len(records)}",
                ", ".join(sorted({sim for _, sim in checked})),
                _pm(*confidence_interval(own)),
                _pm(*confidence_interval(other)),
                _pm(*confidence_interval([r.metric("crosscheck_fitness_gap") for r, _ in checked])),
                f"{stays_up}/{len(checked)}",
            ]
        )
    return Table(
        [
            "Optimiser",
            "Runs cross-checked",
            "Other simulator",
            "Best fitness, own simulator (mean ± CI)",
            "Best fitness, other simulator (mean ± CI)",
            "Fitness gap, other − own (mean ± CI)",
            "Best gait stays up in the other simulator",
        ],
        rows,
    )


def _wall_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        wall = [r.metric("run_wall_seconds") for r in records]
        rows.append(
            [
                name,
                _fmt(float(np.nansum(wall)), 1),
                _pm(*confidence_interval(wall), digits=1),
                _fmt(float(np.nansum([r.metric("episode_wall_seconds") for r in records])), 1),
                _fmt(float(np.nansum([r.metric("episodes_simulated") for r in records])), 0),
                _fmt(float(np.nansum([r.metric("evaluations_requested") for r in records])), 0),
            ]
        )
    header = [
        "Optimiser",
        "Run wall time, sum (s)",
        "Per run (s, mean ± CI)",
        "Episode wall time, sum (s)",
        "Episodes simulated",
        "Evaluations requested",
    ]
    return Table(header, rows)


def _paper_problem(data: ReportData) -> ReportData:
    """The runs of the ``paper`` problem, when the sweep has one: Table 3, Fig. 5 and Fig. 6
    compare optimisers on the paper's protocol, not pooled over problems."""
    from dataclasses import replace

    from gaitbench.analysis.runs import PAPER_PROBLEM, problem_name

    runs = [r for r in data.runs if problem_name(r) == PAPER_PROBLEM]
    return replace(data, runs=runs) if runs else data


def _blocks(
    data: ReportData,
    figures: dict[str, Path],
    benchmark: Sequence[Block] = (),
    after_fig5: Sequence[Block] = (),
) -> list[Block]:
    groups = data.groups()
    fitnesses = sorted({r.fitness for r in data.runs})
    logged = f"parent run `{data.parent_id}`" if data.parent_id else "no run (experiment report)"
    blocks: list[Block] = [
        ("h1", f"gaitbench report: {data.target}"),
        (
            "p",
            f"Tracking URI `{data.tracking_uri}`, experiment `{data.experiment_id}`, report "
            f"logged to {logged}. {len(data.runs)} finished runs: "
            + "; ".join(
                f"**{n}** seeds {', '.join(r.seed for r in rs)}" for n, rs in groups.items()
            )
            + f". Fitness `{', '.join(fitnesses)}`, simulator "
            f"`{_distinct([r.sim for r in data.runs])}`, commit "
            f"`{_distinct([r.commit[:12] for r in data.runs])}`. "
            f"Wall time of the sweep: {_seconds(data.sweep_seconds)}.",
        ),
    ]
    if data.skipped:
        listed = ", ".join(f"`{run_id}` ({status})" for run_id, status in data.skipped)
        blocks.append(("p", f"Left out because they did not finish: {listed}."))
    if len(fitnesses) > 1:
        blocks.append(
            (
                "p",
                "**Warning:** these runs used different fitness functions; "
                "their numbers are not comparable.",
            )
        )
    blocks += benchmark
    paper_note = (
        "The paper's columns are its own Webots results (Darwin-OP, 20 chromosomes × 10 "
        "generations, 5 repetitions), shown for comparison, not recomputed."
    )
    if not _uses_eq3(data):
        paper_note += " These runs do not use Eq. 3, so the paper's numbers are not comparable."
    blocks += [
        ("h2", "Table 3: best fitness per optimiser"),
        (
            "p",
            "Best fitness = each run's `final_best_fitness`, averaged over repetitions (seeds); "
            "the 95 % confidence interval is the paper's Eq. 4 (t for n < 30, z otherwise, "
            "σ = sample standard deviation, ddof = 1). Median and IQR are beside the mean "
            f"because a few seeds can dominate it. The minimum generation is the first at which "
            f"the mean (over repetitions) best-so-far fitness reaches {THRESHOLD}; beside it, "
            f"the first at which it reaches {THRESHOLD} × the best mean final fitness over "
            "the optimisers compared (the reading that reproduces the paper's own column). "
            + paper_note,
        ),
        ("table", _table3_block(_paper_problem(data))),
        ("h2", "Fig. 5: convergence per optimiser"),
        (
            "figure",
            Figure(
                figures["fig5"],
                "Max, min and average fitness of the population and "
                "the best fitness so far per generation, averaged over repetitions; "
                "bands are Eq. 4 95 % intervals.",
            ),
        ),
        *after_fig5,
        ("h2", "Fig. 6: best fitness per optimiser"),
        (
            "figure",
            Figure(
                figures["fig6"],
                "Mean final best fitness with Eq. 4 95 % error bars; "
                "dots are the seeds, crosses the paper's Table 3.",
            ),
        ),
        ("h2", "Anytime performance"),
        (
            "figure",
            Figure(
                figures["anytime"],
                "Best fitness so far against evaluations spent "
                "(mean over repetitions, Eq. 4 band): compares optimisers with "
                "different population sizes on equal budgets.",
            ),
        ),
        ("h2", "Reaching 170 cm"),
        (
            "figure",
            Figure(
                figures["ecdf"],
                "ECDF over repetitions: share of seeds in which some "
                "evaluation had ended at the goal (termination `goal`) within the "
                "budget on the x axis (COCO / IOHprofiler style).",
            ),
        ),
        ("table", _goal_table(data)),
        ("h2", "Pairwise tests on final best fitness"),
        (
            "p",
            "Two-sided Mann–Whitney U per pair of optimisers, p-values Holm-corrected over all "
            "pairs; Vargha–Delaney A is the probability that a seed of A beats a seed of B "
            "(0.5: no difference; 0.71 or more / 0.29 or less is conventionally large). "
            "With few seeds the smallest attainable p is large: read A first.",
        ),
        ("table", _tests_table(data)),
        ("h2", "Initial and last generation"),
        (
            "figure",
            Figure(
                figures["distributions"],
                "Fitness of every chromosome evaluated in "
                "generation 1 (the initial population) and in each run's last "
                "generation (its offspring), pooled over seeds.",
            ),
        ),
        ("table", _distribution_table(data)),
        ("h2", "Best gait per optimiser"),
        (
            "p",
            "The best run's best gait (highest final best fitness over seeds); time to "
            "170 cm is – when it did not get there.",
        ),
        ("table", _best_gait_table(data)),
    ]
    if "speed" in fitnesses:
        blocks += [
            ("h2", "Best walking speed (speed preset)"),
            ("p", "Forward speed of each run's best gait over its full episode."),
            ("table", _speed_table(data)),
        ]
    if any(_other_simulator(r) for r in data.runs):
        blocks += [
            ("h2", "Cross-simulator check"),
            (
                "p",
                "Each run's best chromosome re-evaluated in the other physics engine "
                "(`python -m gaitbench crosscheck <run id>`): a gait that only walks in one "
                "engine learned that engine's quirks. Runs never cross-checked count as –.",
            ),
            ("table", _crosscheck_table(data)),
        ]
    blocks += [
        ("h2", "Wall time"),
        (
            "p",
            f"Whole sweep: {_seconds(data.sweep_seconds)} (the parent run's start to end, "
            "or the first job's start to the last one's end); per optimiser:",
        ),
        ("table", _wall_table(data)),
    ]
    return blocks


def _markdown(blocks: Sequence[Block], out_dir: Path) -> str:
    lines = []
    for kind, content in blocks:
        if kind == "h1":
            lines += [f"# {content}", ""]
        elif kind == "h2":
            lines += [f"## {content}", ""]
        elif kind == "p":
            lines += [content, ""]
        elif kind == "table":
            cells = [[cell.replace("|", "\\|") for cell in row] for row in content.rows]
            lines.append("| " + " | ".join(content.header) + " |")
            lines.append("|" + "---|" * len(content.header))
            lines += ["| " + " | ".join(row) + " |" for row in cells]
            lines.append("")
        elif kind == "figure":
            rel = content.path.relative_to(out_dir).as_posix()
            lines += [f"![{content.path.stem}]({rel})", "", f"*{content.caption}*", ""]
    return "\n".join(lines)


def _inline_html(text: str) -> str:
    text = html.escape(text, quote=False)
    text = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", text)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", text)


_STYLE = (
    "body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}"
    "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:4px 8px;"
    "text-align:right}td:first-child,th{text-align:left}img{max-width:100%}"
    "figcaption{font-style:italic;margin-bottom:1em}"
)


def _html(blocks: Sequence[Block]) -> str:
    """Self-contained (figures embedded), so the page also renders in MLflow's artifact view."""
    title = next((content for kind, content in blocks if kind == "h1"), "gaitbench report")
    parts = [
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
        f"</title><style>{_STYLE}</style></head><body>"
    ]
    for kind, content in blocks:
        if kind in ("h1", "h2"):
            parts.append(f"<{kind}>{_inline_html(content)}</{kind}>")
        elif kind == "p":
            parts.append(f"<p>{_inline_html(content)}</p>")
        elif kind == "table":
            head = "".join(f"<th>{_inline_html(h)}</th>" for h in content.header)
            body = "".join(
                "<tr>" + "".join(f"<td>{_inline_html(c)}</td>" for c in row) + "</tr>"
                for row in content.rows
            )
            parts.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
        elif kind == "figure":
            data = base64.b64encode(content.path.read_bytes()).decode()
            parts.append(
                f"<figure><img src='data:image/png;base64,{data}' "
                f"alt='{html.escape(content.caption)}'>"
                f"<figcaption>{_inline_html(content.caption)}</figcaption></figure>"
            )
    parts.append("</body></html>")
    return "\n".join(parts)


def write_report(data: ReportData, out_dir: Path) -> dict[str, Path]:
    """Write report.md, report.html and figures/*.png into ``out_dir``; return every path."""
    from gaitbench.analysis import lineage, section

    out_dir = Path(out_dir)
    figures_dir = out_dir / "figures"
    paper = _paper_problem(data)
    bench = section.analyse(data)
    lineages = lineage.analyse(paper)
    figures = {
        "fig5": plot_fig5(paper, figures_dir / "fig5_convergence.png"),
        "fig6": plot_fig6(paper, figures_dir / "fig6_best_fitness.png"),
        "anytime": plot_anytime(data, figures_dir / "anytime.png"),
        "ecdf": plot_ecdf(data, figures_dir / "ecdf_goal.png"),
        "distributions": plot_distributions(data, figures_dir / "generation_distributions.png"),
        **section.plot(bench, figures_dir),
        **lineage.plot(lineages, figures_dir),
    }
    blocks = _blocks(
        data, figures, section.blocks(bench, figures), lineage.blocks(lineages, figures)
    )
    markdown = out_dir / "report.md"
    markdown.write_text(_markdown(blocks, out_dir))
    page = out_dir / "report.html"
    page.write_text(_html(blocks))
    return {"markdown": markdown, "html": page, **figures}


# --- command line --------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m gaitbench report",
        description="Compare the optimisers of a sweep: Table 3, Fig. 5, Fig. 6 and more, "
        "read from MLflow; writes report.md and report.html.",
    )
    parser.add_argument("target", help="a parent run id (a multirun's sweep) or an experiment name")
    parser.add_argument(
        "--tracking-uri",
        help="MLflow store (default: $MLFLOW_TRACKING_URI, else sqlite:///<cwd>/mlflow.db)",
    )
    parser.add_argument("--out", type=Path, help="output folder (default: ./reports/<target>)")
    return parser


def _check_store(uri: str) -> None:
    """Fail fast on a server that is down, and never let a mistyped sqlite path create an
    empty store just to report that it is empty."""
    from gaitbench_plugins.mlflow_tracker import check_reachable

    if uri.startswith(("http://", "https://")):
        try:
            check_reachable(uri)
        except ValueError as error:
            raise ReportError(str(error)) from None
    elif uri.startswith("sqlite:///") and uri != "sqlite:///:memory:":
        path = Path(uri[len("sqlite:///") :])
        if not path.is_file():
            raise ReportError(
                f"no MLflow store at {path} (set --tracking-uri or MLFLOW_TRACKING_URI)"
            )


def main(argv: list[str] | None = None) -> None:
    """``python -m gaitbench report``: exit 2 with one line on a user error."""
    from gaitbench_plugins.mlflow_tracker import resolve_tracking_uri, runs_table_link

    args = _parser().parse_args(argv)
    uri = resolve_tracking_uri(args.tracking_uri)
    try:
        _check_store(uri)
        from mlflow.tracking import MlflowClient

        client = MlflowClient(tracking_uri=uri)
        data = collect(client, args.target, uri)
    except ReportError as error:
        print(f"gaitbench report: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    out_dir = args.out or Path("reports") / re.sub(r"[^\w.-]", "_", args.target)
    paths = write_report(data, out_dir.resolve())
    print(f"Report: {paths['markdown']}\n        {paths['html']}")
    if data.parent_id:
        from mlflow.exceptions import MlflowException

        try:
            client.log_artifacts(data.parent_id, str(out_dir.resolve()), ARTIFACT_PATH)
        except (MlflowException, OSError) as error:
            message = str(error).splitlines()[0]
            print(
                f"gaitbench report: error: could not log to run {data.parent_id}: {message}",
                file=sys.stderr,
            )
            raise SystemExit(1) from None
        print(f"Logged to run {data.parent_id} under artifacts/{ARTIFACT_PATH}/")
    print(runs_table_link(uri, data.experiment_id))
