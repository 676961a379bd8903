"""One protocol's tables, from its runs: Table 3 of Salehi et al. (2018) with the robust and
the paper's numbers beside it, and the tables the paper omits (goal, generations, best gait,
speed, cross-check, final re-evaluation, wall time).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitbench.analysis.data import ReportData
from gaitbench.analysis.document import DASH, Table, distinct, fmt_number, plus_minus
from gaitbench.analysis.paper import PAPER_TABLE3, THRESHOLD, paper_key
from gaitbench.analysis.ranking import AS_OPTIMISED
from gaitbench.analysis.runs import generation_fitness, metric_matrix
from gaitbench.analysis.stats import (
    confidence_interval,
    curve_interval,
    first_generation_reaching,
    median_iqr,
)
from gaitbench.results import schema
from gaitbench.results.schema import RunRecord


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
    #: The mean value as optimised (``fitness/final_best``), beside the ranked mean.
    as_optimised: float = math.nan
    #: The other reading of "converging to 0.6": the first generation whose mean best-so-far
    #: reaches 0.6 x the best mean final fitness over the compared optimisers.
    reaching_share: int | None = None


def table3(data: ReportData, threshold: float = THRESHOLD, paper: bool = True) -> list[Table3Row]:
    """Table 3 from the runs: the ranked value over repetitions (the paper's Webots numbers
    beside it only on the paper's protocol, ``paper``), and when the mean curve
    (best-so-far, averaged over repetitions) first reaches ``threshold``, and
    ``threshold`` x the best mean final fitness (the reading that reproduces the paper's column).
    """
    rows, mean_curves = [], []
    for name, records in data.groups().items():
        finals = [r.metric(data.key) for r in records]
        mean, half = confidence_interval(finals)
        median, q1, q3 = median_iqr(finals)
        mean_curve, _ = curve_interval(metric_matrix(records, schema.BEST))
        mean_curves.append(mean_curve)
        key = paper_key(name)
        rows.append(
            Table3Row(
                optimizer=name,
                pop_size=distinct([r.pop_size for r in records]),
                generations=distinct([r.generations for r in records]),
                repetitions=len(records),
                mean=mean,
                half_width=half,
                median=median,
                q1=q1,
                q3=q3,
                reaching=first_generation_reaching(mean_curve, threshold),
                paper=PAPER_TABLE3[key] if key and paper else None,
                as_optimised=confidence_interval([r.metric(AS_OPTIMISED) for r in records])[0],
            )
        )
    level = relative_threshold(rows, threshold)
    for row, mean_curve in zip(rows, mean_curves, strict=True):
        row.reaching_share = first_generation_reaching(mean_curve, level)
    return rows


def relative_threshold(rows: Sequence[Table3Row], share: float = THRESHOLD) -> float:
    """``share`` x the best mean final fitness as optimised over the rows, the scale of the
    best-so-far curves it is read on (NaN without any)."""
    means = [row.as_optimised for row in rows if np.isfinite(row.as_optimised)]
    return share * max(means) if means else math.nan


def table3_table(data: ReportData, winner: str | None, paper: bool) -> Table:
    """Table 3, rows by the ranked mean; bold only the ``winner`` the tests support; the
    paper's Webots columns only on its protocol (``paper``)."""
    rows = table3(data, paper=paper)
    ranked = "Best fitness (mean)" if data.key == AS_OPTIMISED else f"`{data.key}` (mean)"
    header = [
        "Optimiser",
        "Chromosomes",
        "Generations",
        "Repetitions",
        ranked,
        "± (Eq. 4)",
        "95 % CI",
        "Median",
        "IQR (Q1–Q3)",
        f"First gen. ≥ {THRESHOLD}",
        f"First gen. ≥ {THRESHOLD} × best mean (= {fmt_number(relative_threshold(rows), 3)})",
    ]
    if data.key != AS_OPTIMISED:
        header.append(f"As optimised, `{AS_OPTIMISED}` (mean)")
    if paper:
        header += ["Paper best fitness (Webots)", f"Paper first gen. ≥ {THRESHOLD} (Webots)"]
    cells = []
    for row in rows:
        interval = (
            "["
            + f"{fmt_number(row.mean - row.half_width, 3)}, "
            + f"{fmt_number(row.mean + row.half_width, 3)}]"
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
                fmt_number(row.mean, 4),
                fmt_number(row.half_width, 4),
                interval,
                fmt_number(row.median, 4),
                f"{fmt_number(row.q1, 3)}–{fmt_number(row.q3, 3)}",
                str(row.reaching) if row.reaching else DASH,
                str(row.reaching_share) if row.reaching_share else DASH,
            ]
        )
        if data.key != AS_OPTIMISED:
            cells[-1].append(fmt_number(row.as_optimised, 4))
        if paper:
            cells[-1] += [
                fmt_number(paper_fitness) if row.paper else "n/a",
                (str(paper_generation) if paper_generation else DASH) if row.paper else "n/a",
            ]
    names = [row.optimizer for row in rows]
    return Table(header, cells, bold=names.index(winner) if winner in names else None)


def goal_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        hits = np.array([schema.first_goal_evaluation(r.evaluations) for r in records])
        reached = np.isfinite(hits)
        rows.append(
            [
                name,
                f"{int(reached.sum())}/{len(records)}",
                fmt_number(float(np.median(hits[reached])), 1) if reached.any() else DASH,
                fmt_number(float(hits[reached].min()), 0) if reached.any() else DASH,
            ]
        )
    header = [
        "Optimiser",
        "Repetitions reaching 170 cm",
        "Median evaluations to first goal",
        "Fewest evaluations",
    ]
    return Table(header, rows)


def distribution_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        first, last = generation_fitness(records, False), generation_fitness(records, True)
        goals = [
            sum(row["termination"] == "goal" for row in r.evaluations if row["generation"] == 1)
            for r in records
        ]
        rows.append(
            [
                name,
                str(first.size),
                fmt_number(float(np.median(first)), 3) if first.size else DASH,
                fmt_number(float(first.max()), 3) if first.size else DASH,
                f"{sum(goals)}/{first.size}" if first.size else DASH,
                str(last.size),
                fmt_number(float(np.median(last)), 3) if last.size else DASH,
                fmt_number(float(last.max()), 3) if last.size else DASH,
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


def best_gait_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        best = max(records, key=lambda r: r.metric(data.key))
        distance = confidence_interval([r.metric(schema.DISTANCE) for r in records])
        speed = confidence_interval([r.metric(schema.SPEED) for r in records])
        rows.append(
            [
                name,
                best.seed,
                fmt_number(best.metric(data.key)),
                fmt_number(best.metric(schema.DISTANCE), 3),
                fmt_number(best.metric(schema.SPEED), 3),
                fmt_number(best.metric(schema.LATERAL_DRIFT), 3),
                fmt_number(best.metric(schema.GOAL_TIME), 2),
                plus_minus(*distance),
                plus_minus(*speed),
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


def speed_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        speeds = [r.metric(schema.SPEED) for r in records]
        fastest = max(records, key=lambda r: r.metric(schema.SPEED))
        rows.append(
            [
                name,
                fmt_number(fastest.metric(schema.SPEED), 3),
                fastest.seed,
                fmt_number(fastest.metric(schema.DISTANCE), 3),
                plus_minus(*confidence_interval(speeds)),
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


def other_simulator(record: RunRecord) -> str | None:
    """The simulator a run's best gait was cross-checked in (``gaitbench crosscheck``), if any."""
    return next((sim for sim in schema.crosschecked_sims(record.final) if sim != record.sim), None)


def crosscheck_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        checked = [(r, other_simulator(r)) for r in records]
        checked = [(r, sim) for r, sim in checked if sim]
        if not checked:
            rows.append([name, f"0/{len(records)}", "–", "–", "–", "–", "–"])
            continue
        own = [r.metric(schema.crosscheck_metric(r.sim, "fitness")) for r, _ in checked]
        other = [r.metric(schema.crosscheck_metric(sim, "fitness")) for r, sim in checked]
        stays_up = sum(r.metric(schema.crosscheck_metric(sim, "fell")) == 0 for r, sim in checked)
        gaps = [r.metric(schema.crosscheck_gap("fitness_gap")) for r, _ in checked]
        rows.append(
            [
                name,
                f"{len(checked)}/{len(records)}",
                ", ".join(sorted({sim for _, sim in checked})),
                plus_minus(*confidence_interval(own)),
                plus_minus(*confidence_interval(other)),
                plus_minus(*confidence_interval(gaps)),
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


def final_rows(data: ReportData) -> list[tuple[str, list[RunRecord], float, float]]:
    """Per optimiser with re-evaluated runs: its runs, the mean best fitness at the run's
    step and at the final step; ordered by the final step's mean (the faithful ranking)."""
    rows = []
    for name, records in data.groups().items():
        checked = [r for r in records if math.isfinite(r.metric(schema.FINAL_TIME_STEP))]
        if checked:
            fast = float(np.mean([r.metric(schema.FINAL_BEST) for r in checked]))
            faithful = float(np.mean([r.metric(schema.FAITHFUL_BEST_FITNESS) for r in checked]))
            rows.append((name, checked, fast, faithful))
    return sorted(rows, key=lambda row: -row[3])


def final_table(data: ReportData) -> Table:
    rows = final_rows(data)
    fast_rank = {row[0]: rank for rank, row in enumerate(sorted(rows, key=lambda r: -r[2]), 1)}
    body = []
    for rank, (name, checked, _, _) in enumerate(rows, 1):
        steps = distinct(
            [f"{float(r.params.get('sim.time_step', 'nan')) * 1e3:g}" for r in checked]
        )
        finals = distinct([f"{r.metric(schema.FINAL_TIME_STEP) * 1e3:g}" for r in checked])
        body.append(
            [
                name,
                f"{len(checked)}/{len(data.groups()[name])}",
                f"{steps} / {finals}",
                plus_minus(*confidence_interval([r.metric(schema.FINAL_BEST) for r in checked])),
                plus_minus(
                    *confidence_interval([r.metric(schema.FAITHFUL_BEST_FITNESS) for r in checked])
                ),
                plus_minus(*confidence_interval([r.metric(schema.FAITHFUL_GAP) for r in checked])),
                str(fast_rank[name]),
                str(rank),
            ]
        )
    header = [
        "Optimiser",
        "Runs re-evaluated",
        "Time step, run / final (ms)",
        "Best fitness at the run's step (mean ± CI)",
        "Best fitness at the final step (mean ± CI)",
        "Gap, final − run (mean ± CI)",
        "Rank at the run's step",
        "Rank at the final step",
    ]
    return Table(header, body)


def wall_table(data: ReportData) -> Table:
    rows = []

    def total(records: list[RunRecord], key: str, digits: int) -> str:
        return fmt_number(float(np.nansum([r.metric(key) for r in records])), digits)

    for name, records in data.groups().items():
        wall = [r.metric(schema.RUN_SECONDS) for r in records]
        rows.append(
            [
                name,
                fmt_number(float(np.nansum(wall)), 1),
                plus_minus(*confidence_interval(wall), digits=1),
                fmt_number(
                    float(np.nansum([r.metric(schema.EPISODE_SECONDS) for r in records])), 1
                ),
                fmt_number(
                    float(np.nansum([r.metric(schema.EPISODES_SIMULATED) for r in records])), 0
                ),
                fmt_number(
                    float(np.nansum([r.metric(schema.EVALUATIONS_REQUESTED) for r in records])), 0
                ),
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
