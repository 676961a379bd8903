"""The report's sentences about its runs that no test stands behind: the title, the versions,
how the runs depart from the paper's protocol or differ in versions, what generation 1 kept and
how the two time steps rank.
"""

from __future__ import annotations

import math

from gaitbench import versions
from gaitbench.analysis.data import ReportData
from gaitbench.analysis.document import distinct
from gaitbench.analysis.paper import (
    PAPER_EPISODE_SECONDS,
    PAPER_GENERATIONS,
    PAPER_POP_SIZE,
    PAPER_REPETITIONS,
)
from gaitbench.analysis.protocol_tables import final_rows
from gaitbench.analysis.ranking import AS_OPTIMISED


def final_step_sentence(data: ReportData) -> str:
    """The two steps' orders, and what the report ranks by (the one ranking line's value)."""
    rows = final_rows(data)
    faithful = [row[0] for row in rows]
    fast = [row[0] for row in sorted(rows, key=lambda r: -r[2])]
    ranks = f"Every ranking of this report is by `{data.key}`."
    if faithful == fast:
        return f"Both steps rank the optimisers alike: {' > '.join(faithful)}. {ranks}"
    return (
        f"The rankings disagree: at the run's step {' > '.join(fast)}, at the final step "
        f"{' > '.join(faithful)}. {ranks}"
    )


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
