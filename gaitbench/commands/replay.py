"""``python -m gaitbench replay <run id>``: see a run's best gait (docs/replay.md).

Researchers would rather watch a gait than read its 87 coefficients. The command reads the
run's ``config.yaml`` and ``best_chromosome.json`` back through the tracker's run store,
re-simulates the best chromosome with the simulator's recorder (:func:`gaitbench.replay.render`),
logs the page and pictures to the run under ``replay/``, and checks that the outcome is the
logged one. A simulator without a recorder is one line and exit status 2.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gaitbench.commands import ArgumentParser, fail, store_arguments

if TYPE_CHECKING:
    from gaitbench.results.store import RunStore


def _parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog="python -m gaitbench replay",
        description="Re-simulate a run's best chromosome; write an HTML animation and pictures.",
    )
    parser.add_argument("run_id", help="the run id of one optimisation run")
    store_arguments(parser)
    parser.add_argument("--out", type=Path, help="output folder (default: replays/<run id>)")
    return parser


def main(argv: list[str] | None = None, store: RunStore | None = None) -> None:
    """Exit 2 with one line on a user error, 1 when the outcome differs from the logged one."""
    from gaitbench.replay import ARTIFACT_PATH, COMPARED, ReplayError, differences, render
    from gaitbench.results.store import StoreError, command_store, load_best

    args = _parser().parse_args(argv)
    try:
        store = store or command_store(args.tracker, args.tracking_uri)
        with tempfile.TemporaryDirectory() as folder:
            cfg, best = load_best(store, args.run_id, Path(folder))
        chromosome = np.array(list(best["genes"].values()), dtype=float)
        out_dir = (args.out or Path("replays") / args.run_id).resolve()
        replay = render(cfg, chromosome, out_dir, run_id=args.run_id)
        for path in replay.files:
            store.log_artifacts(args.run_id, path, ARTIFACT_PATH)
    except (ReplayError, StoreError) as error:
        fail("replay", error)
    evaluation = replay.evaluation
    print(
        f"Replayed run {args.run_id}: {evaluation.termination}, distance "
        f"{evaluation.distance:.3f} m, fitness {evaluation.fitness:.4f}"
    )
    for path in replay.files:
        print(f"  {path}")
    print(f"Logged to run {args.run_id} under artifacts/{ARTIFACT_PATH}/")
    mismatch = differences(best["evaluation"], evaluation)
    if mismatch:
        print("gaitbench replay: the outcome differs from the logged one:", file=sys.stderr)
        for line in mismatch:
            print(f"  {line}", file=sys.stderr)
        raise SystemExit(1)
    print("Outcome identical to the logged evaluation (" + ", ".join(COMPARED) + ").")
