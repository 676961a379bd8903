"""``python -m gaitbench archive <parent run id>... --out DIR``: the raw data of sweeps, as a
folder of Parquet tables with a checksummed manifest that ``report``, ``report --against`` and
``verify`` read without the store (gaitbench.archive, docs/archive.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from gaitbench.commands import fail, store_arguments, target_arguments

if TYPE_CHECKING:
    from gaitbench.results.store import RunStore


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m gaitbench archive",
        description="Write the runs of sweeps (protocol, metrics, curves, evaluations, best "
        "chromosomes, versions) as Parquet, with a manifest of sha256 checksums.",
    )
    target_arguments(parser)
    store_arguments(parser)
    parser.add_argument("--out", type=Path, required=True, help="the archive's folder")
    return parser


def main(argv: list[str] | None = None, store: RunStore | None = None) -> None:
    """Exit 2 with one line on a user error (an unknown run, a folder that holds files)."""
    from gaitbench import archive
    from gaitbench.results.store import StoreError, command_store

    argv = sys.argv[1:] if argv is None else argv
    args = _parser().parse_args(argv)
    out = args.out.expanduser().resolve()
    if out.exists() and any(out.iterdir()):
        fail("archive", f"--out {out}: the folder is not empty; give a new one")
    try:
        store = store or command_store(args.tracker, args.tracking_uri)
        archive.write(store, args.targets, out, archive.command_line(["archive", *argv]))
    except StoreError as error:
        fail("archive", error)
    print(f"Archive: {out}\n  {archive.sizes(out)}")
