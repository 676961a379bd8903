"""``python -m gaitbench export <parent run id | experiment>``: a sweep in IOHprofiler format.

Reads the runs back through the tracker's run store exactly as the report does
(:func:`gaitbench.analysis.data.collect`), and writes them with
:mod:`gaitbench.analysis.ioh_export` for IOHanalyzer and iohinspector.
See docs/report.md, "Export for IOHanalyzer".
"""

from __future__ import annotations

import json
import re
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from gaitbench.commands import (
    ArgumentParser,
    collect_sweep,
    plural,
    store_arguments,
    target_arguments,
)

if TYPE_CHECKING:
    from gaitbench.results.store import RunStore


def _parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog="python -m gaitbench export",
        description="Write a sweep's runs in the IOHprofiler format (one folder per optimiser), "
        "read from the tracker's store, for IOHanalyzer or iohinspector.",
    )
    target_arguments(parser)
    store_arguments(parser)
    parser.add_argument("--out", type=Path, help="output folder (default: ./ioh/<target>)")
    return parser


def best_chromosomes(store, run_ids: list[str]) -> dict[str, list[float]]:
    """Each run's best chromosome (``best_chromosome.json``), where the run logged one."""
    from gaitbench.results.schema import BEST_CHROMOSOME

    found = {}
    with tempfile.TemporaryDirectory() as folder:
        for run_id in run_ids:
            path = store.fetch(run_id, BEST_CHROMOSOME, Path(folder))
            try:
                genes = json.loads(path.read_text())["genes"]
                found[run_id] = [float(value) for value in genes.values()]
            except (AttributeError, OSError, KeyError, ValueError):  # none, or not readable
                continue
    return found


def main(argv: list[str] | None = None, store: RunStore | None = None) -> None:
    """Exit 2 with one line for an unknown run or experiment, or a missing store."""
    args = _parser().parse_args(argv)
    from gaitbench.analysis import ioh_export
    from gaitbench.analysis.runs import problem_run

    store, data = collect_sweep("export", args, store)
    runs = [problem_run(r) for records in data.groups().values() for r in records]
    out_dir = (args.out or Path("ioh") / re.sub(r"[^\w.-]", "_", "+".join(args.targets))).resolve()
    written = ioh_export.write(runs, out_dir, best_chromosomes(store, [r.run_id for r in runs]))
    exported = sum(1 for r in runs if r.fitness.size)
    print(
        f"IOHprofiler data: {out_dir} ({plural(exported, 'run')}, "
        f"{plural(len(written), 'optimiser x problem file')}); load it in IOHanalyzer or with "
        "iohinspector.DataManager().add_folder(...)"
    )
    missing = [r.run_id for r in runs if not r.fitness.size]
    if missing:
        print(f"Not exported (no evaluations.csv): {', '.join(missing)}")
