"""One protocol's part of the report as blocks: Table 3, Fig. 5, Fig. 6 and the other tables
and figures of its runs, each with the sentence that says what it shows.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from gaitbench.analysis.data import ReportData, is_paper_protocol
from gaitbench.analysis.document import Block, Figure, duration
from gaitbench.analysis.paper import SPEED_FITNESS, THRESHOLD, uses_eq3
from gaitbench.analysis.protocol_tables import (
    best_gait_table,
    crosscheck_table,
    distribution_table,
    final_rows,
    final_table,
    goal_table,
    other_simulator,
    speed_table,
    table3_table,
    wall_table,
)
from gaitbench.analysis.ranking import AS_OPTIMISED, split
from gaitbench.analysis.sweep_prose import final_step_sentence, first_generation_line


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
        ("table", table3_table(data, winner, paper)),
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
            ("table", goal_table(data)),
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
        ("table", distribution_table(data)),
        ("h2", f"Best gait per optimiser{of}"),
        (
            "p",
            f"The best run's best gait (highest `{data.key}` over seeds); time to "
            "170 cm is – when it did not get there.",
        ),
        ("table", best_gait_table(data)),
    ]
    if SPEED_FITNESS in fitnesses:
        blocks += [
            ("h2", f"Best walking speed (speed preset){of}"),
            ("p", "Forward speed of each run's best gait over its full episode."),
            ("table", speed_table(data)),
        ]
    if any(other_simulator(r) for r in data.runs):
        blocks += [
            ("h2", f"Cross-simulator check{of}"),
            (
                "p",
                "Each run's best chromosome re-evaluated in the other physics engine "
                "(`python -m gaitbench crosscheck <run id>`): a gait that only walks in one "
                "engine learned that engine's quirks. Runs never cross-checked count as –.",
            ),
            ("table", crosscheck_table(data)),
        ]
    if final_rows(data):
        blocks += [
            ("h2", f"Final re-evaluation at a faithful time step{of}"),
            (
                "p",
                "Each run's best gait simulated again at `sim.final_time_step` "
                "(`final_top_k` gaits per run, docs/simulator.md): optimising at a fast step "
                "is fine if the result holds where the simulator is faithful. "
                + final_step_sentence(data),
            ),
            ("table", final_table(data)),
        ]
    blocks += [
        ("h2", f"Wall time{of}"),
        (
            "p",
            f"Whole sweep: {duration(data.sweep_seconds)} (the parent run's start to end, "
            "or the first job's start to the last one's end); per optimiser:",
        ),
        ("table", wall_table(data)),
    ]
    return blocks
