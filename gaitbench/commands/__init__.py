"""The sub-commands that read tracked runs back: ``report``, ``export``, ``replay``,
``crosscheck``, ``archive`` (and ``verify``, which reads an archive). Each is argparse over a
:class:`gaitbench.results.store.RunStore`; none imports a tracker. ``python -m gaitbench
<command>`` runs the module's ``main(argv)``; ``main(argv, store)`` reads ``store`` instead of
the one ``--tracker`` names (tests, notebooks)."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:
    from gaitbench.results.store import RunStore


class ArgumentParser(argparse.ArgumentParser):
    """argparse, with a user error as one line (argparse's own prints the usage first, which
    buries the error under the command's whole synopsis); ``--help`` still shows the usage."""

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def plural(count: int, noun: str) -> str:
    """``1 episode``, ``2 episodes``: the count with its noun, as a sentence says it."""
    return f"{count} {noun}" + ("" if count == 1 else "s")


def store_arguments(parser: argparse.ArgumentParser) -> None:
    """``--tracker`` and ``--tracking-uri``: which run store a command reads, and where it is."""
    parser.add_argument(
        "--tracker",
        help="the tracker whose runs to read (default: the one conf/config.yaml picks, mlflow)",
    )
    parser.add_argument(
        "--tracking-uri",
        help="where its store is (default: as a run would log, for MLflow "
        "$MLFLOW_TRACKING_URI, else sqlite:///<cwd>/mlflow.db)",
    )


def fail(command: str, message: object, status: int = 2) -> NoReturn:
    """One line on stderr, then exit: 2 for a user error."""
    print(f"gaitbench {command}: error: {message}", file=sys.stderr)
    raise SystemExit(status)


def target_arguments(parser: argparse.ArgumentParser) -> None:
    """``targets``: one sweep, or several whose runs pair by problem and seed."""
    parser.add_argument(
        "targets",
        nargs="+",
        metavar="target",
        help="a parent run id (a multirun's sweep), an experiment name or an archive folder "
        "(gaitbench archive); several: their runs together, paired by problem and seed (e.g. a "
        "later sweep of more optimisers)",
    )


def collect_sweep(
    command: str, args: argparse.Namespace, store: RunStore | None
) -> tuple[Any, Any]:
    """``(store, sweep)``: the store ``--tracker``/``--tracking-uri`` name (or ``store``) and the
    runs of ``args.targets`` read from it, or from the archive a target names; one line and
    exit 2 if either cannot be had."""
    from gaitbench.analysis.data import collect_many
    from gaitbench.archive import ArchiveStore, Sources, is_archive
    from gaitbench.results.store import StoreError, command_store

    try:
        archives = {t: ArchiveStore(t) for t in args.targets if is_archive(t)}
        if archives:
            store = Sources(
                archives, store or (lambda: command_store(args.tracker, args.tracking_uri))
            )
        else:
            store = store or command_store(args.tracker, args.tracking_uri)
        return store, collect_many(store, args.targets)
    except StoreError as error:
        fail(command, error)
