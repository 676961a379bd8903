"""``python -m gaitbench robustness <run id>``: how a run's best gait fares off its own world.

Reads the run's ``config.yaml`` and ``best_chromosome.json`` through the run store (as
``crosscheck`` does), simulates the best gait and the gait model's reference walk in every
world of a deterministic grid (friction x lateral push, payload and slope sweeps;
:mod:`gaitbench.robustness`) with the run's simulator, spread over the evaluator's
workers, and logs ``robustness/robustness.csv``, ``robustness_map.png`` and
``robustness_sweeps.png`` to the run, with the metrics ``robustness_survival_<gait>`` (share
of the map's episodes survived). See docs/worlds.md.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from omegaconf import OmegaConf

from gaitbench.commands import ArgumentParser, fail, plural, store_arguments
from gaitbench.results import schema

if TYPE_CHECKING:
    from gaitbench.results.store import RunStore


#: How this command spells the grid's keys, for its one-line refusals.
FLAGS = {
    "friction": "--friction",
    "push": "--push",
    "payload": "--payload",
    "slope_deg": "--slope",
    "push_start": "--push-start",
}


class RobustnessError(Exception):
    """A user error: one line, exit status 2."""


def _floats(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        message = f"{text!r} is not a comma-separated list of numbers"
        raise argparse.ArgumentTypeError(message) from None
    if not values or not all(np.isfinite(values)):
        raise argparse.ArgumentTypeError(f"{text!r}: give finite numbers")
    return values


def _parser() -> ArgumentParser:
    from gaitbench.robustness import Grid

    grid = Grid()
    parser = ArgumentParser(
        prog="python -m gaitbench robustness",
        description="Simulate a run's best gait and the reference over a grid of worlds; log "
        "the map (friction x lateral push), the payload and slope sweeps, and a CSV to the run.",
    )
    parser.add_argument("run_id", help="the run id of a finished gaitbench run")
    for name, default, unit in (
        ("friction", grid.friction, "foot-ground friction"),
        ("push", grid.push, "lateral push impulses (N·s)"),
        ("payload", grid.payload, "torso payloads (kg)"),
        ("slope", grid.slope_deg, "forward slopes (deg, > 0 downhill)"),
    ):
        parser.add_argument(
            f"--{name}",
            type=_floats,
            default=default,
            help=f"{unit}, comma-separated (default {','.join(f'{v:g}' for v in default)})",
        )
    parser.add_argument("--push-start", type=float, default=grid.push_start, help="s")
    parser.add_argument("--seconds", type=float, help="episode length (default: the run's)")
    parser.add_argument("--evaluator", default="process", choices=("serial", "process"))
    parser.add_argument("--workers", type=int, default=0, help="0: one per core")
    parser.add_argument("--output", type=Path, help="also keep the files in this folder")
    store_arguments(parser)
    return parser


def evaluate_grid(run_cfg, best: dict, grid, evaluator_name: str, workers: int) -> list[dict]:
    """The rows of every gait (best, and the reference if the gait model has one) x world."""
    from gaitbench import plugins
    from gaitbench.commands.crosscheck import chromosome
    from gaitbench.config import ConfigError, check_config
    from gaitbench.robustness import check_grid, gaits_of, simulate

    try:
        check_config(run_cfg)
        check_grid(grid, float(run_cfg.sim.max_seconds), FLAGS)
    except (ConfigError, ValueError) as error:
        raise RobustnessError(str(error)) from None
    gait = plugins.get("gait_model", run_cfg.gait.plugin)(run_cfg.gait)
    gaits = gaits_of(gait, chromosome(best, list(gait.layout.names)))
    cfg = OmegaConf.merge(run_cfg, {"evaluator": {"plugin": evaluator_name, "workers": workers}})
    evaluator = plugins.get("evaluator", evaluator_name)(cfg)
    try:
        return simulate(gaits, grid, evaluator)
    finally:
        evaluator.close()


def main(argv: list[str] | None = None, store: RunStore | None = None) -> None:
    """``python -m gaitbench robustness``: exit 2 with one line on a user error."""
    from gaitbench.commands.crosscheck import CrosscheckError
    from gaitbench.results.store import StoreError, command_store, load_best
    from gaitbench.robustness import Grid, check_grid, title, write

    args = _parser().parse_args(argv)
    grid = Grid(
        friction=args.friction,
        push=args.push,
        payload=args.payload,
        slope_deg=args.slope,
        push_start=args.push_start,
    )
    try:
        check_grid(grid, math.inf, FLAGS)  # the episode's length is checked once it is known
    except ValueError as error:
        fail("robustness", error)
    try:
        store = store or command_store(args.tracker, args.tracking_uri)
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            run_cfg, best = load_best(store, args.run_id, folder)
            if args.seconds is not None:
                run_cfg.sim.max_seconds = float(args.seconds)
            table = evaluate_grid(run_cfg, best, grid, args.evaluator, args.workers)
            out = folder / schema.ROBUSTNESS_DIR
            paths, metrics = write(table, grid, out, title(f"run {args.run_id[:8]}", run_cfg))
            store.log_metrics(args.run_id, metrics)
            store.log_artifacts(args.run_id, out, schema.ROBUSTNESS_DIR)
            if args.output is not None:
                args.output.mkdir(parents=True, exist_ok=True)
                for path in paths:
                    (args.output / path.name).write_bytes(path.read_bytes())
    except (RobustnessError, CrosscheckError, StoreError) as error:
        fail("robustness", error)
    print(f"run {args.run_id}: {plural(len(table), 'episode')} in {run_cfg.sim.plugin}")
    for gait in dict.fromkeys(r["gait"] for r in table):
        picked = [r for r in table if r["gait"] == gait and r["sweep"] == "map"]
        print(
            f"  {gait:<9} survived {metrics[schema.robustness_metric(gait)]:.0%} of the map, "
            f"mean distance {np.mean([r['distance'] for r in picked]):.3f} m"
        )
    print(f"  logged to the run as artifacts/{schema.ROBUSTNESS_DIR}/ and robustness_* metrics")
