"""The sub-commands that read tracked runs back: ``report``, ``export``, ``replay``,
``crosscheck``. Each is argparse over a :class:`gaitbench.results.store.RunStore`; none imports
a tracker. ``python -m gaitbench <command>`` runs the module's ``main(argv)``; ``main(argv,
store)`` reads ``store`` instead of the one ``--tracker`` names (tests, notebooks)."""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn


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
