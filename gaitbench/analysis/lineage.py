"""The report's lineage sections, from each run's ``lineage.parquet`` (gaitbench.lineage).

* **Operator credit**: per optimiser and operator class (crossover only, mutated, clone, or a
  baseline's ``sampled`` / ``de_trial``), the share of children better than all their parents
  and the share of the best-so-far's improvements they made, with Eq. 4 CIs over seeds.
* **Diversity**: per generation, the optimiser's population (rows alive then) as the mean
  pairwise distance in bound-normalised gene space and the share of distinct genomes.
* **Gene drift**: how far each run's best chromosome moved from its initial population's
  mean, per gene group (kind and plane), in bound widths.
* **At the bounds**: per problem and optimiser, the share of the best chromosome's genes
  within :data:`BOUND_TOLERANCE` of the box: a best gait pressed against the box says the box,
  not the optimiser, limited it.

Every statistic is a pure function of a :class:`gaitbench.lineage.LineageTable`; :func:`analyse`
applies them to a report's runs, :func:`plot` and :func:`blocks` render them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gaitbench.analysis.document import Block, Figure, Table, plus_minus
from gaitbench.analysis.figures import draw_band, new_figure, optimizer_style, save_figure
from gaitbench.analysis.stats import confidence_interval, curve_interval, share_interval
from gaitbench.lineage import CLONE, CROSSOVER, MUTATED, LineageTable

if TYPE_CHECKING:
    from gaitbench.analysis.data import ReportData

#: Operator classes in the order tables list them; baselines' origins follow.
OPERATORS = (CROSSOVER, MUTATED, CLONE, "de_trial", "sampled", "unknown")
#: Gene groups of the drift table: by kind (the gait model's equations), then by plane.
KINDS = ("poly", "A", "B", "C")
PLANES = ("sagittal", "frontal")
#: A gene "sits on a bound" when it is within this share of its bound width of one.
BOUND_TOLERANCE = 0.01


# --- operator credit ---------------------------------------------------------------------------


@dataclass
class Credit:
    """One run's children of one operator class."""

    children: int
    #: Children whose fitness beats every parent's (children with known parents only).
    better_than_parents: float
    #: Times a child of this class raised the run's best-so-far (after generation 1).
    improvements: int


def parent_fitness(table: LineageTable) -> np.ndarray:
    """Per row, the best fitness of its recorded parents (NaN without parents)."""
    fitness = table["fitness"].astype(float)
    best = np.full(len(table), -np.inf)
    known = np.zeros(len(table), dtype=bool)
    for column in ("parent_1", "parent_2"):
        if column not in table.columns:
            continue
        ids = table[column].astype(float)
        has = np.isfinite(ids) & (ids >= 0)
        best[has] = np.maximum(best[has], fitness[ids[has].astype(int)])
        known |= has
    return np.where(known, best, np.nan)


def improvements(table: LineageTable) -> np.ndarray:
    """Rows (after generation 1, in chromosome_id order) that raised the best-so-far."""
    fitness = table["fitness"].astype(float)
    previous = np.concatenate([[-np.inf], np.maximum.accumulate(fitness)[:-1]])
    return (table["generation"] > 1) & (fitness > previous)


def operator_credit(table: LineageTable) -> dict[str, Credit]:
    """Per operator class present in the run (generation 1 excluded)."""
    fitness = table["fitness"].astype(float)
    parents = parent_fitness(table)
    improved = improvements(table)
    operators = table["operator"].astype(str)
    later = table["generation"] > 1
    credit = {}
    for operator in dict.fromkeys(operators[later]):
        rows = later & (operators == operator)
        with_parents = rows & np.isfinite(parents)
        better = fitness[with_parents] > parents[with_parents]
        credit[operator] = Credit(
            children=int(rows.sum()),
            better_than_parents=float(better.mean()) if better.size else math.nan,
            improvements=int((rows & improved).sum()),
        )
    return credit


@dataclass
class CreditRow:
    """One optimiser and operator class over seeds: per-seed shares, their mean and bootstrap
    interval (:func:`gaitbench.analysis.stats.share_interval`)."""

    optimizer: str
    operator: str
    children: int
    #: Mean share of the optimiser's children that are of this class.
    children_share: tuple[float, float, float]
    better_than_parents: tuple[float, float, float]
    #: Share of the run's best-so-far improvements made by this class.
    improvement_share: tuple[float, float, float]
    improvements: int


def credit_rows(tables: dict[str, list[LineageTable]]) -> list[CreditRow]:
    rows = []
    for optimizer, runs in tables.items():
        credits = [operator_credit(t) for t in runs]
        present = [op for op in OPERATORS if any(op in c for c in credits)]
        present += sorted({op for c in credits for op in c} - set(present))
        for operator in present:
            children, better, improved, shares = [], [], [], []
            for credit in credits:
                total = sum(c.children for c in credit.values())
                total_improvements = sum(c.improvements for c in credit.values())
                mine = credit.get(operator, Credit(0, math.nan, 0))
                children.append(mine.children)
                shares.append(mine.children / total if total else math.nan)
                better.append(mine.better_than_parents)
                improved.append(
                    mine.improvements / total_improvements if total_improvements else math.nan
                )
            rows.append(
                CreditRow(
                    optimizer=optimizer,
                    operator=operator,
                    children=int(sum(children)),
                    children_share=share_interval(shares),
                    better_than_parents=share_interval(better),
                    improvement_share=share_interval(improved),
                    improvements=int(
                        sum(c.get(operator, Credit(0, 0, 0)).improvements for c in credits)
                    ),
                )
            )
    return rows


# --- diversity ---------------------------------------------------------------------------------


def normalised(table: LineageTable) -> np.ndarray:
    """Genes as shares of their bound width; genes with equal bounds are left out."""
    layout = table.layout
    free = layout.upper > layout.lower
    return (table.genes[:, free] - layout.lower[free]) / (layout.upper - layout.lower)[free]


def population(table: LineageTable, generation: int) -> np.ndarray:
    """Rows in the optimiser's population after ``generation`` (asked by then, alive then)."""
    alive = table["alive_until"].astype(float)
    return (table["generation"] <= generation) & (alive >= generation)


def mean_pairwise_distance(z: np.ndarray) -> float:
    """Mean Euclidean distance over pairs, divided by √genes (an RMS gap per gene, 0..1)."""
    from scipy.spatial.distance import pdist

    if len(z) < 2:
        return math.nan
    return float(pdist(z).mean() / math.sqrt(z.shape[1]))


def diversity(table: LineageTable) -> tuple[np.ndarray, np.ndarray]:
    """Per generation 1..G: mean pairwise distance and distinct share of the population."""
    z = normalised(table)
    generations = int(table["generation"].max()) if len(table) else 0
    distance, distinct = np.full(generations, math.nan), np.full(generations, math.nan)
    for g in range(1, generations + 1):
        members = population(table, g)
        if members.any():
            distance[g - 1] = mean_pairwise_distance(z[members])
            distinct[g - 1] = len(np.unique(z[members], axis=0)) / members.sum()
    return distance, distinct


def _stack(curves: Sequence[np.ndarray]) -> np.ndarray:
    """Repetitions x generations, cut to the shortest, as the report's Fig. 5 does."""
    length = min((c.size for c in curves), default=0)
    return np.array([c[:length] for c in curves]).reshape(len(curves), length)


# --- gene drift --------------------------------------------------------------------------------


def gene_groups(table: LineageTable) -> dict[str, np.ndarray]:
    """Masks over the free genes: one per kind present, then per plane."""
    layout = table.layout
    free = layout.upper > layout.lower
    kinds, planes = np.array(layout.kinds)[free], np.array(layout.planes)[free]
    groups = {kind: kinds == kind for kind in KINDS if (kinds == kind).any()}
    groups |= {plane: planes == plane for plane in PLANES if (planes == plane).any()}
    return groups


def drift(table: LineageTable) -> tuple[dict[str, float], dict[str, float]]:
    """(best, reference) per gene group: the mean |gene − initial mean| in bound widths of the
    run's best chromosome, and of an average generation-1 member (how far chance alone is)."""
    z = normalised(table)
    first = table["generation"] == 1
    centre = z[first].mean(axis=0)
    best = np.abs(z[int(np.argmax(table["fitness"]))] - centre)
    spread = np.abs(z[first] - centre).mean(axis=0)
    groups = gene_groups(table)
    return (
        {name: float(best[mask].mean()) for name, mask in groups.items()},
        {name: float(spread[mask].mean()) for name, mask in groups.items()},
    )


# --- genes at the bounds ------------------------------------------------------------------------


def at_bounds(table: LineageTable) -> tuple[float, float]:
    """(best, generation 1): the share of the best chromosome's free genes within
    :data:`BOUND_TOLERANCE` of a bound, and the same share over generation 1 (chance)."""
    z = normalised(table)
    near = (z <= BOUND_TOLERANCE) | (z >= 1 - BOUND_TOLERANCE)
    best = near[int(np.argmax(table["fitness"]))]
    return float(best.mean()), float(near[table["generation"] == 1].mean())


def bound_rows(data: ReportData) -> dict[tuple[str, str], tuple[list[float], list[float]]]:
    """(protocol, optimiser) -> per-seed shares (best, generation 1), over every protocol
    (named as the report names it: gaitbench.analysis.ranking.labels)."""
    from gaitbench.analysis.ranking import labels, protocol

    names = labels([protocol(r) for r in data.runs])
    rows: dict[tuple[str, str], tuple[list[float], list[float]]] = {}
    for name, records in data.groups().items():
        for record in records:
            if record.lineage is not None:
                best, first = at_bounds(record.lineage)
                shares = rows.setdefault((names[protocol(record)], name), ([], []))
                shares[0].append(best)
                shares[1].append(first)
    return dict(sorted(rows.items(), key=lambda item: item[0][0]))


def bounds_table(rows: dict[tuple[str, str], tuple[list[float], list[float]]]) -> Table:
    def share(values: list[float]) -> str:
        return _share(share_interval(values))

    body = [
        [problem, name, str(len(best)), share(best), f"{100 * max(best):.1f} %", share(first)]
        for (problem, name), (best, first) in rows.items()
    ]
    header = [
        "Problem",
        "Optimiser",
        "Runs",
        "Best gait's genes at a bound (mean [95 % bootstrap CI])",
        "Most in one run",
        "Generation 1 (chance)",
    ]
    return Table(header, body)


# --- the section -------------------------------------------------------------------------------


@dataclass
class LineageSection:
    """Every number of the lineage sections, per optimiser (runs without lineage left out)."""

    tables: dict[str, list[LineageTable]]
    missing: list[str]
    credit: list[CreditRow]
    #: optimiser -> (distance matrix, distinct-share matrix), repetitions x generations.
    diversity: dict[str, tuple[np.ndarray, np.ndarray]]
    #: optimiser -> group -> per-seed drift of the best; "generation 1" -> the reference.
    drift: dict[str, dict[str, list[float]]]
    #: Over every problem of the report, not only the paper's: :func:`bound_rows`.
    bounds: dict[tuple[str, str], tuple[list[float], list[float]]]


def analyse(data: ReportData, every_problem: ReportData | None = None) -> LineageSection:
    """The sections for ``data`` (the report's paper-problem runs); the bounds table over
    ``every_problem`` (default: ``data``)."""
    tables: dict[str, list[LineageTable]] = {}
    missing = []
    for name, records in data.groups().items():
        for record in records:
            if record.lineage is None:
                missing.append(record.run_id)
            else:
                tables.setdefault(name, []).append(record.lineage)
    curves = {name: [diversity(t) for t in runs] for name, runs in tables.items()}
    drifts: dict[str, dict[str, list[float]]] = {}
    reference: dict[str, list[float]] = {}
    for name, runs in tables.items():
        for table in runs:
            best, spread = drift(table)
            for group, value in best.items():
                drifts.setdefault(name, {}).setdefault(group, []).append(value)
            for group, value in spread.items():
                reference.setdefault(group, []).append(value)
    if reference:
        drifts["generation 1 member (reference)"] = reference
    return LineageSection(
        tables=tables,
        missing=missing,
        credit=credit_rows(tables),
        diversity={
            name: (_stack([d for d, _ in c]), _stack([s for _, s in c]))
            for name, c in curves.items()
        },
        drift=drifts,
        bounds=bound_rows(every_problem or data),
    )


def plot(section: LineageSection, folder: Path) -> dict[str, Path]:
    if not section.tables:
        return {}
    return {"diversity": plot_diversity(section, folder / "diversity.png")}


def plot_diversity(section: LineageSection, path: Path) -> Path:
    """Two panels: mean pairwise distance and distinct share per generation, per optimiser."""
    from matplotlib.ticker import MaxNLocator

    fig, axes = new_figure(2, 1, width=5.2, height=3.6)
    axis_labels = ("mean pairwise distance (bound widths)", "distinct share of the population")
    for column, axis_label in enumerate(axis_labels):
        ax = axes[0, column]
        for i, (name, matrices) in enumerate(section.diversity.items()):
            mean, half = curve_interval(matrices[column])
            x = np.arange(1, mean.size + 1)
            legend = f"{name} (n = {len(matrices[0])})"
            draw_band(
                ax,
                x,
                mean,
                half,
                len(matrices[0]),
                bounds=(0.0, 1.0),
                label=legend,
                lw=2,
                **optimizer_style(i),
            )
        ax.set_xlabel("generation")
        ax.set_ylabel(axis_label)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    return save_figure(fig, path)


def _share(interval: tuple[float, float, float]) -> str:
    mean, low, high = interval
    if not np.isfinite(mean):
        return "–"
    if not np.isfinite(low):
        return f"{100 * mean:.1f} %"
    return f"{100 * mean:.1f} % [{100 * low:.1f}–{100 * high:.1f}]"


def credit_table(section: LineageSection) -> Table:
    rows = [
        [
            r.optimizer,
            r.operator,
            str(r.children),
            _share(r.children_share),
            _share(r.better_than_parents),
            str(r.improvements),
            _share(r.improvement_share),
        ]
        for r in section.credit
    ]
    header = [
        "Optimiser",
        "Operator",
        "Children",
        "Share of children (mean [95 % bootstrap CI])",
        "Better than every parent (mean [95 % bootstrap CI])",
        "Improvements of the best so far",
        "Share of improvements (mean [95 % bootstrap CI])",
    ]
    return Table(header, rows)


def drift_table(section: LineageSection) -> Table:
    groups = list(dict.fromkeys(g for d in section.drift.values() for g in d))
    rows = [
        [name] + [plus_minus(*confidence_interval(d.get(g, [])), digits=3) for g in groups]
        for name, d in section.drift.items()
    ]
    return Table(["Optimiser", *groups], rows)


def blocks(section: LineageSection, figures: dict[str, Path]) -> list[Block]:
    if not section.tables:
        return [
            ("h2", "Lineage"),
            ("p", "No run of this report logged `lineage.parquet`: no lineage sections."),
        ]
    out: list[Block] = []
    if section.missing:
        out.append(("p", f"Runs without a lineage file, left out: {', '.join(section.missing)}."))
    out += [
        ("h2", "Diversity per generation (beside Fig. 5)"),
        (
            "figure",
            Figure(
                figures["diversity"],
                "The optimiser's population after each generation (the rows of lineage.parquet "
                "asked by then and still alive): mean pairwise Euclidean distance of the genes "
                "as shares of their bound widths, divided by √genes, and the share of distinct "
                "genomes; mean over seeds with Eq. 4 bands, cut to [0, 1].",
            ),
        ),
        ("h2", "Operator credit"),
        (
            "p",
            "Children after generation 1 by how they were made: `crossover` (crossed, unlike "
            "both parents), `mutated` (a gene redrawn, after crossover or not), `clone` (equal "
            "to a parent: not crossed, or two identical parents); baselines record `de_trial` "
            "(a DE trial vector, its parent the target it may replace), `sampled` (drawn from "
            "a distribution, no parents) or `unknown`. *Better than every parent*: share of "
            "the class's children whose fitness beats all their parents'. *Share of "
            "improvements*: of the times a run's best so far rose, the share this class made; "
            "compare it with its share of children. Means over seeds with 95 % percentile "
            "bootstrap intervals, which stay inside 0–100 %.",
        ),
        ("table", credit_table(section)),
        ("h2", "Gene drift of the best gaits"),
        (
            "p",
            "Per gene group (kind: `poly`, TFS `A`, `B`, `C`; plane: sagittal, frontal), the "
            "mean |gene − generation-1 mean| of each run's best chromosome, in bound widths; "
            "mean ± Eq. 4 CI over seeds. The last row is the same figure for an average "
            "generation-1 member: a group whose best moved no further than that was not "
            "shaped by the search.",
        ),
        ("table", drift_table(section)),
    ]
    if section.bounds:
        out += [
            ("h2", "Best gaits at the box's bounds"),
            (
                "p",
                "Per problem and optimiser, the share of each run's best chromosome's genes "
                f"within {100 * BOUND_TOLERANCE:g} % of their bound width of a bound (mean ± Eq. 4 "
                "CI over seeds, and the largest), beside the same share over generation 1. "
                "Best gaits with many genes on the bounds were stopped by the box: a faster or "
                "better gait may lie outside it.",
            ),
            ("table", bounds_table(section.bounds)),
        ]
    return out
