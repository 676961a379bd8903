"""The whole report, put together: the header (title, verdict, warnings, the ranking), the
benchmark section (:mod:`.benchmark_section`), the lineage section (:mod:`.lineage`) and each
protocol's part (:mod:`.protocol_section`), written as Markdown and HTML by :mod:`.document`.
:func:`write_report` is what ``python -m gaitbench report`` calls.
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

from gaitbench.analysis import benchmark_figures, benchmark_section, lineage
from gaitbench.analysis.benchmark_analysis import Benchmark, analyse
from gaitbench.analysis.data import ReportData, is_paper_protocol
from gaitbench.analysis.document import Block, distinct, duration, to_html, to_markdown
from gaitbench.analysis.figures import (
    plot_anytime,
    plot_distributions,
    plot_ecdf,
    plot_fig5,
    plot_fig6,
)
from gaitbench.analysis.headline import headline, supported_winner
from gaitbench.analysis.protocol_section import protocol_blocks
from gaitbench.analysis.ranking import AS_OPTIMISED, ranking_change, ranking_line, split
from gaitbench.analysis.sweep_prose import (
    protocol_difference,
    title,
    version_difference,
    versions_line,
)
from gaitbench.results import schema

#: Where the report goes inside the reported run's artifacts.
ARTIFACT_PATH = schema.REPORT_DIR


def _header_blocks(
    data: ReportData, bench: Benchmark, verdict: str, sections: dict[str, ReportData]
) -> list[Block]:
    """Title, verdict, warnings, what the runs are, the one ranking and its protocols."""
    fitnesses = sorted({r.fitness for r in data.runs})
    if data.parent_id:
        logged = f"parent run `{data.parent_id}`"
    elif data.parents:
        logged = "parent runs " + ", ".join(f"`{parent}`" for parent in data.parents)
    else:
        logged = "no run (experiment report)"
    blocks: list[Block] = [("h1", title(data))]
    if verdict:
        blocks.append(("verdict", verdict))
    difference = protocol_difference(data)
    if difference:
        blocks.append(("warning", difference[0].upper() + difference[1:]))
    mixed = version_difference(data)
    if mixed:
        blocks.append(("warning", mixed))
    blocks += [
        (
            "p",
            f"Sweep `{data.target}`. Tracking URI `{data.location}`, experiment "
            f"`{data.experiment_id}`, report "
            f"logged to {logged}. {len(data.runs)} finished runs: "
            + "; ".join(
                (f"{name}: " if len(sections) > 1 else "")
                + ", ".join(
                    f"**{n}** seeds {', '.join(r.seed for r in rs)}"
                    for n, rs in part.groups().items()
                )
                for name, part in sections.items()
            )
            + f". Fitness `{', '.join(fitnesses)}`, simulator "
            f"`{distinct([r.sim for r in data.runs])}`, commit "
            f"`{distinct([r.commit[:12] for r in data.runs])}`. "
            f"Wall time of the sweep: {duration(data.sweep_seconds)}. {versions_line(data)}",
        ),
    ]
    key = bench.key
    change = ranking_change([section.groups() for section in sections.values()], key)
    text = f"**Ranking:** {ranking_line(data.runs, key)} {change.sentence(key)}".strip()
    if key != AS_OPTIMISED and bench.winners:
        changed = sum(ranked != optimised for ranked, optimised in bench.winners.values())
        text += (
            f" The tested winner (paired Wilcoxon, Holm over every protocol's pairs, the same "
            f"family for either value) changes on {changed} of {len(bench.winners)} protocols."
        )
    blocks.append(("p", text))
    listed = "; ".join(
        f"**{name}**: {split(section.runs).popitem()[0].describe()}"
        for name, section in sections.items()
    )
    count = len(sections)
    blocks.append(
        (
            "p",
            f"**Protocols:** {listed}."
            + (
                f" The {count} protocols are never pooled: each table below is one protocol's."
                if count > 1
                else ""
            ),
        )
    )
    if data.skipped:
        listed = ", ".join(f"`{run_id}` ({status})" for run_id, status in data.skipped)
        blocks.append(("p", f"Left out because they did not finish: {listed}."))
    return blocks


def _section_figures(data: ReportData, folder: Path, suffix: str) -> dict[str, Path]:
    """One protocol's figures; ``suffix`` keeps the names of several sections apart."""
    paper = is_paper_protocol(split(data.runs).popitem()[0])
    figures = {
        "fig5": plot_fig5(data, folder / f"fig5_convergence{suffix}.png"),
        "fig6": plot_fig6(data, folder / f"fig6_best_fitness{suffix}.png", paper=paper),
        "anytime": plot_anytime(data, folder / f"anytime{suffix}.png"),
        "distributions": plot_distributions(data, folder / f"generation_distributions{suffix}.png"),
    }
    ecdf = plot_ecdf(data, folder / f"ecdf_goal{suffix}.png")
    if ecdf is not None:
        figures["ecdf"] = ecdf
    return figures


def _slug(name: str) -> str:
    return "_" + re.sub(r"[^\w.-]+", "_", name).strip("_")


def write_report(data: ReportData, out_dir: Path, family: str = "all") -> dict[str, Path]:
    """Write report.md, report.html and figures/*.png into ``out_dir``; return every path.
    ``family``: the tests' family (gaitbench.analysis.significance.FAMILIES)."""
    out_dir = Path(out_dir)
    figures_dir = out_dir / "figures"
    bench = analyse(data, family=family)
    data = replace(data, ranked_by=bench.key)
    sections = data.sections()
    first = next(iter(sections.values()), data)
    lineages = lineage.analyse(first, data)
    figures = {**benchmark_figures.plot(bench, figures_dir), **lineage.plot(lineages, figures_dir)}
    answer = headline(data, bench)
    blocks = _header_blocks(data, bench, answer.sentence, sections)
    blocks += benchmark_section.blocks(bench, figures)
    several = len(sections) > 1
    for index, (name, part) in enumerate(sections.items()):
        found = _section_figures(part, figures_dir, _slug(name) if index else "")
        suffix = _slug(name) if index else ""
        figures.update({f"{key}{suffix}": path for key, path in found.items()})
        winner = supported_winner(bench, name, part)
        after = lineage.blocks(lineages, figures) if not index else ()
        blocks += protocol_blocks(name, part, found, winner, after, heading=several)
    markdown = out_dir / "report.md"
    text = to_markdown(blocks, out_dir)
    markdown.write_text(text)
    page = out_dir / "report.html"
    page.write_text(to_html(text, title(data), out_dir))
    return {"markdown": markdown, "html": page, **figures}
