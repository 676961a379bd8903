"""``python -m gaitbench report <parent run id | experiment name>``: the comparison report of a
sweep, read back through the tracker's run store and logged back to its parent run
(docs/report.md)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

from gaitbench.commands import (
    ArgumentParser,
    collect_sweep,
    fail,
    store_arguments,
    target_arguments,
)

if TYPE_CHECKING:
    from gaitbench.results.store import RunStore


def _parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog="python -m gaitbench report",
        description="Compare the optimisers of a sweep: Table 3, Fig. 5, Fig. 6 and more, "
        "read from the tracker's store; writes report.md and report.html.",
    )
    target_arguments(parser)
    store_arguments(parser)
    parser.add_argument("--out", type=Path, help="output folder (default: ./reports/<target>)")
    parser.add_argument(
        "--family",
        default="all",
        help="the tests' family for Holm: 'all' (default: every pairwise test of the report, "
        "over all its problems) or 'per-problem' (each problem's tests alone, labelled so)",
    )
    return parser


def main(argv: list[str] | None = None, store: RunStore | None = None) -> None:
    """Exit 2 with one line on a user error, 1 if the report cannot be logged back."""
    args = _parser().parse_args(argv)
    from gaitbench.analysis.benchmark import FAMILIES
    from gaitbench.analysis.report import ARTIFACT_PATH, write_report
    from gaitbench.results.store import StoreError

    if args.family not in FAMILIES:
        fail("report", f"--family {args.family!r}: allowed are {', '.join(map(repr, FAMILIES))}")

    store, data = collect_sweep("report", args, store)
    out_dir = args.out or Path("reports") / re.sub(r"[^\w.-]", "_", "+".join(args.targets))
    out_dir = out_dir.resolve()
    paths = write_report(data, out_dir, family=args.family)
    print(f"Report: {paths['markdown']}\n        {paths['html']}")
    for parent in [data.parent_id] if data.parent_id else data.parents:
        try:
            store.log_artifacts(parent, out_dir, ARTIFACT_PATH)
        except StoreError as error:
            fail("report", error, status=1)
        print(f"Logged to run {parent} under artifacts/{ARTIFACT_PATH}/")
    hint = store.browse_hint(data.experiment_id)
    if hint:
        print(hint)
