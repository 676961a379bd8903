"""The comparison report's tables and prose: Table 3, Fig. 5 and Fig. 6 of Salehi et al. (2018),
and what they omit.

This module turns a :class:`~gaitbench.analysis.data.ReportData` into the report's tables and
prose, with the statistics of :mod:`.stats`, the paper's numbers of :mod:`.paper` and the
rankings of :mod:`.ranking`; :mod:`.writer` puts them together with the figures and the
benchmark section, and :mod:`.document` writes the result as Markdown and HTML. The command
(``python -m gaitbench report``) is :mod:`gaitbench.commands.report`. See docs/report.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaitbench import versions
from gaitbench.analysis.data import ReportData, is_paper_protocol
from gaitbench.analysis.document import (
    DASH,
    Block,
    Figure,
    Table,
    duration,
    fmt_number,
    plus_minus,
)
from gaitbench.analysis.paper import (
    PAPER_EPISODE_SECONDS,
    PAPER_GENERATIONS,
    PAPER_POP_SIZE,
    PAPER_REPETITIONS,
    PAPER_TABLE3,
    SPEED_FITNESS,
    THRESHOLD,
    paper_key,
    uses_eq3,
)
from gaitbench.analysis.ranking import (
    AS_OPTIMISED,
    split,
)
from gaitbench.analysis.stats import (
    confidence_interval,
    curve_interval,
    first_generation_reaching,
    generation_fitness,
    median_iqr,
    metric_matrix,
)
from gaitbench.results import schema
from gaitbench.results.schema import RunRecord

#: Where the report goes inside the reported run's artifacts.
ARTIFACT_PATH = schema.REPORT_DIR


def distinct(values: Sequence[str]) -> str:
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


def _table3_block(data: ReportData, winner: str | None, paper: bool) -> Table:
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


def _goal_table(data: ReportData) -> Table:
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


def _distribution_table(data: ReportData) -> Table:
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


def _best_gait_table(data: ReportData) -> Table:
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


def _speed_table(data: ReportData) -> Table:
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


def _other_simulator(record: RunRecord) -> str | None:
    """The simulator a run's best gait was cross-checked in (``gaitbench crosscheck``), if any."""
    return next((sim for sim in schema.crosschecked_sims(record.final) if sim != record.sim), None)


def _crosscheck_table(data: ReportData) -> Table:
    rows = []
    for name, records in data.groups().items():
        checked = [(r, _other_simulator(r)) for r in records]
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


def _final_rows(data: ReportData) -> list[tuple[str, list[RunRecord], float, float]]:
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


def _final_table(data: ReportData) -> Table:
    rows = _final_rows(data)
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


def _final_verdict(data: ReportData) -> str:
    """The two steps' orders, and what the report ranks by (the one ranking line's value)."""
    rows = _final_rows(data)
    faithful = [row[0] for row in rows]
    fast = [row[0] for row in sorted(rows, key=lambda r: -r[2])]
    ranks = f"Every ranking of this report is by `{data.key}`."
    if faithful == fast:
        return f"Both steps rank the optimisers alike: {' > '.join(faithful)}. {ranks}"
    return (
        f"The rankings disagree: at the run's step {' > '.join(fast)}, at the final step "
        f"{' > '.join(faithful)}. {ranks}"
    )


def _wall_table(data: ReportData) -> Table:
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


def _paper_problem(data: ReportData) -> ReportData:
    """The runs of the first protocol section (the paper's, when the sweep has it): the
    headline's and the lineage's runs, never pooled over protocols."""
    return next(iter(data.sections().values()), data)


def first_generation_line(data: ReportData) -> str | None:
    """A sentence when runs ended with the best gait of generation 1 (which every optimiser of
    a seed shares): all of them means the protocol compared nothing beyond it."""
    kept = 0
    for record in data.runs:
        first = [row["fitness"] for row in record.evaluations if row["generation"] == 1]
        best = record.metric(AS_OPTIMISED)
        kept += bool(first) and math.isfinite(best) and max(first) >= best
    if not kept:
        return None
    if kept == len(data.runs):
        return (
            "Every optimiser's best gait is the shared generation-1 best, on every seed: no "
            "optimiser improved on the initial population, so these runs compare nothing "
            "beyond generation 1 (not a fault of the report)."
        )
    return (
        f"{kept} of {len(data.runs)} runs ended with the best gait of the shared generation 1 "
        "(no improvement on the initial population)."
    )


def title(data: ReportData) -> str:
    """The sweep by experiment, problem and date (of its first run, UTC), not by a run id."""
    from datetime import UTC, datetime

    from gaitbench.analysis.runs import problem_name

    experiment = data.experiment or f"experiment {data.experiment_id}"
    problems = distinct([problem_name(r) for r in data.runs])
    start = min((r.start_ms for r in data.runs), default=0) / 1000
    day = datetime.fromtimestamp(start, UTC).strftime("%Y-%m-%d")
    return f"gaitbench report: {experiment}, problem {problems}, {day}"


def protocol_difference(data: ReportData) -> str | None:
    """What of the paper's protocol (population, generations, episode length, repetitions) the
    runs of Table 3 did not follow, as a sentence; None if they followed it."""
    runs = _paper_problem(data)
    groups = runs.groups()
    pops = distinct([r.pop_size for r in runs.runs])
    generations = distinct([r.generations for r in runs.runs])
    seconds = distinct(
        [
            f"{float(r.params['sim.max_seconds']):g}"
            for r in runs.runs
            if "sim.max_seconds" in r.params
        ]
    )
    repetitions = distinct([str(len(records)) for records in groups.values()])
    ours = (pops, generations, seconds or str(PAPER_EPISODE_SECONDS), repetitions)
    paper = (
        str(PAPER_POP_SIZE),
        str(PAPER_GENERATIONS),
        str(PAPER_EPISODE_SECONDS),
        str(PAPER_REPETITIONS),
    )
    if all(_same(a, b) for a, b in zip(ours, paper, strict=True)):
        return None
    return (
        f"these runs do not follow the paper's protocol ({PAPER_POP_SIZE} chromosomes × "
        f"{PAPER_GENERATIONS} generations, {PAPER_EPISODE_SECONDS:g}-s episodes, "
        f"{PAPER_REPETITIONS} repetitions): here {pops} chromosomes × {generations} "
        f"generations, {seconds or '?'}-s episodes, repetitions per optimiser: {repetitions}. "
        "The paper's "
        "Webots columns are for orientation only, not numbers to compare with."
    )


def versions_line(data: ReportData) -> str:
    """The versions the runs recorded (gaitbench.versions), each name with its distinct
    values, as a sentence."""
    recorded = [r.versions for r in data.runs if r.versions]
    if not recorded:
        return "Versions: not recorded (runs logged before gaitbench recorded them)."
    names = sorted({name for v in recorded for name in v} - {versions.COMMIT})
    listed = ", ".join(
        f"{name} {' / '.join(sorted({v.get(name, 'unrecorded') for v in recorded}))}"
        for name in names
    )
    return f"Versions: {listed}."


def version_difference(data: ReportData) -> str | None:
    """One line naming the versions that differ between the runs this report pairs, or None."""
    differences = versions.differing(r.versions for r in data.runs)
    if not differences:
        return None
    return (
        f"These runs were made under different versions ({versions.describe(differences)}): "
        "a difference between them may be the engine's or the library's, not the optimiser's."
    )


def _same(ours: str, paper: str) -> bool:
    try:
        return float(ours) == float(paper)
    except ValueError:
        return False


def protocol_blocks(
    name: str,
    data: ReportData,
    figures: dict[str, Path],
    winner: str | None,
    after_fig5: Sequence[Block] = (),
    heading: bool = False,
) -> list[Block]:
    """One protocol's tables and figures (``figures`` by their plain names)."""
    fitnesses = sorted({r.fitness for r in data.runs})
    protocol = split(data.runs).popitem()[0]
    paper = is_paper_protocol(protocol)
    of = f" ({name})" if heading else ""
    blocks: list[Block] = []
    if heading:
        blocks += [("h2", f"Protocol {name}"), ("p", protocol.describe() + ".")]
    kept = first_generation_line(data)
    if kept:
        blocks.append(("warning" if kept.startswith("Every") else "p", kept))
    paper_note = (
        "The paper's columns are its own Webots results (Darwin-OP, 20 chromosomes × 10 "
        "generations, 5 repetitions), shown for comparison, not recomputed."
        if paper
        else "The paper's Webots columns are not shown: these runs are not the paper's protocol."
    )
    bold = (
        f"The bold row is {winner}, whom the paired tests separate from every other optimiser."
        if winner
        else "No row is bold: the paired tests separate no optimiser from every other."
    )
    blocks += [
        ("h2", f"Table 3: best fitness per optimiser{of}"),
        (
            "p",
            f"Value = each run's `{data.key}` (the report's ranking), averaged over repetitions "
            "(seeds), rows in the order of that mean; "
            "the 95 % confidence interval is the paper's Eq. 4 (t for n < 30, z otherwise, "
            "σ = sample standard deviation, ddof = 1). Median and IQR are beside the mean "
            f"because a few seeds can dominate it. The minimum generation is the first at which "
            f"the mean (over repetitions) best-so-far fitness reaches {THRESHOLD}; beside it, "
            f"the first at which it reaches {THRESHOLD} × the best mean final fitness over "
            f"the optimisers compared (the reading that reproduces the paper's own column). {bold} "
            + paper_note,
        ),
        ("table", _table3_block(data, winner, paper)),
        ("h2", f"Fig. 5: convergence per optimiser{of}"),
        (
            "figure",
            Figure(
                figures["fig5"],
                "Max, min and average fitness of the population and "
                "the best fitness so far per generation (as optimised), averaged over "
                "repetitions; bands are Eq. 4 95 % intervals.",
            ),
        ),
        *after_fig5,
        ("h2", f"Fig. 6: best fitness per optimiser{of}"),
        (
            "figure",
            Figure(
                figures["fig6"],
                f"Mean `{data.key}` (the report's ranking) with Eq. 4 95 % error bars; dots are "
                "the seeds"
                + (
                    ", open grey circles the same runs as optimised"
                    if data.key != AS_OPTIMISED
                    else ""
                )
                + (", crosses the paper's Table 3." if paper else "."),
            ),
        ),
        ("h2", f"Anytime performance{of}"),
        (
            "figure",
            Figure(
                figures["anytime"],
                "Best fitness so far against evaluations spent "
                "(mean over repetitions, Eq. 4 band): compares optimisers with "
                "different population sizes on equal budgets.",
            ),
        ),
    ]
    if uses_eq3(fitnesses):
        blocks += [
            ("h2", f"Reaching 170 cm{of}"),
            (
                "figure",
                Figure(
                    figures["ecdf"],
                    "ECDF over repetitions: share of seeds in which some "
                    "evaluation had ended at the goal (termination `goal`) within the "
                    "budget on the x axis (COCO / IOHprofiler style).",
                ),
            )
            if figures.get("ecdf")
            else ("p", "No run reached 170 cm within its budget, so there is no ECDF to draw."),
            ("table", _goal_table(data)),
        ]
    blocks += [
        ("h2", f"Initial and last generation{of}"),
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
        ("h2", f"Best gait per optimiser{of}"),
        (
            "p",
            f"The best run's best gait (highest `{data.key}` over seeds); time to "
            "170 cm is – when it did not get there.",
        ),
        ("table", _best_gait_table(data)),
    ]
    if SPEED_FITNESS in fitnesses:
        blocks += [
            ("h2", f"Best walking speed (speed preset){of}"),
            ("p", "Forward speed of each run's best gait over its full episode."),
            ("table", _speed_table(data)),
        ]
    if any(_other_simulator(r) for r in data.runs):
        blocks += [
            ("h2", f"Cross-simulator check{of}"),
            (
                "p",
                "Each run's best chromosome re-evaluated in the other physics engine "
                "(`python -m gaitbench crosscheck <run id>`): a gait that only walks in one "
                "engine learned that engine's quirks. Runs never cross-checked count as –.",
            ),
            ("table", _crosscheck_table(data)),
        ]
    if _final_rows(data):
        blocks += [
            ("h2", f"Final re-evaluation at a faithful time step{of}"),
            (
                "p",
                "Each run's best gait simulated again at `sim.final_time_step` "
                "(`final_top_k` gaits per run, docs/simulator.md): optimising at a fast step "
                "is fine if the result holds where the simulator is faithful. "
                + _final_verdict(data),
            ),
            ("table", _final_table(data)),
        ]
    blocks += [
        ("h2", f"Wall time{of}"),
        (
            "p",
            f"Whole sweep: {duration(data.sweep_seconds)} (the parent run's start to end, "
            "or the first job's start to the last one's end); per optimiser:",
        ),
        ("table", _wall_table(data)),
    ]
    return blocks
