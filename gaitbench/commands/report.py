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
    parser.add_argument(
        "--against",
        type=Path,
        metavar="ARCHIVE",
        help="an archive (gaitbench archive) whose runs join these, paired by problem and seed; "
        "refused if a problem's protocol differs",
    )
    return parser


def main(argv: list[str] | None = None, store: RunStore | None = None) -> None:
    """Exit 2 with one line on a user error, 1 if the report cannot be logged back."""
    args = _parser().parse_args(argv)
    from gaitbench.analysis.significance import FAMILIES
    from gaitbench.analysis.writer import ARTIFACT_PATH, write_report
    from gaitbench.results.store import StoreError

    if args.family not in FAMILIES:
        fail("report", f"--family {args.family!r}: allowed are {', '.join(map(repr, FAMILIES))}")
    named = list(args.targets)
    if args.against is not None:
        from gaitbench.archive import MANIFEST, is_archive

        if not is_archive(args.against):
            fail("report", f"--against {args.against}: not an archive (it has no {MANIFEST})")
        args.targets = [*named, str(args.against)]
    store, data = collect_sweep("report", args, store)
    if args.against is not None:
        _check_against(store, data, str(args.against))
    out_dir = args.out or Path("reports") / re.sub(r"[^\w.-]", "_", "+".join(named))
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


def _check_against(store, data, folder: str) -> None:
    """Exit 2 naming the keys when the new runs' protocol is not the archive's; a line on
    stderr naming the versions that differ, and one on stdout with what was paired."""
    import sys

    from gaitbench.archive import check_against
    from gaitbench.results.store import StoreError

    archive = store.archives[folder]
    new = [r for r in data.runs if r.run_id not in archive.rows()]
    try:
        differing = check_against(store, new, archive)
    except StoreError as error:
        fail("report", error)
    if differing:
        print(f"gaitbench report: warning: {differing}", file=sys.stderr)
    both = {r.seed for r in new} & {r.seed for r in archive.records().values()}
    seeds = sorted(
        both,
        key=lambda s: (not s.lstrip("-").isdigit(), int(s) if s.lstrip("-").isdigit() else 0, s),
    )
    print(
        f"Against {archive.location}: {len(new)} new runs beside {len(archive.rows())} archived, "
        f"seeds in both: {', '.join(seeds) or 'none'}"
    )
