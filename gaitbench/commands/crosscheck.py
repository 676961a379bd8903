"""``python -m gaitbench crosscheck <run id> [sim=mujoco]``: does a run's best gait transfer?

A gait that walks in one physics engine only has learned that engine's quirks. This command
reads a tracked run's ``config.yaml`` and ``best_chromosome.json`` back through the tracker's
run store, re-evaluates the best chromosome in the run's own simulator and in another one (by
default the other registered simulator, when there is exactly one other) with the run's gait
model, fitness and episode rules, and logs the transfer gap to the same run: metrics
``crosscheck_<sim>_fitness``,
``_distance``, ``_lateral_drift``, ``_fell`` for both simulators, ``crosscheck_fitness_gap``
and ``crosscheck_distance_gap`` (other minus own), and ``crosscheck/<sim>.json``.
See docs/mujoco.md.
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gaitbench.commands import ArgumentParser, fail, store_arguments

if TYPE_CHECKING:
    from gaitbench.results.store import RunStore
from gaitbench.results import schema

#: Keys both simulators have but which each engine needs at its own value.
ENGINE_KEYS = {"plugin", "time_step"}
ARTIFACT_PATH = schema.CROSSCHECK_DIR


class CrosscheckError(Exception):
    """A user error (missing gene, bad override): one line, exit status 2."""


def _parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog="python -m gaitbench crosscheck",
        description="Re-evaluate a run's best chromosome in another simulator; log the gap.",
    )
    parser.add_argument("run_id", help="the run id of a finished gaitbench run")
    parser.add_argument(
        "overrides",
        nargs="*",
        help="sim=<name> (default: the other registered simulator, if there is one other) "
        "and sim.<key>=<value>",
    )
    store_arguments(parser)
    return parser


def other_sim(own: str) -> str:
    """The simulator to compare with when none is named: the only other one registered."""
    from gaitbench import plugins

    others = [name for name in plugins.registry().names("simulator") if name != own]
    if len(others) != 1:
        listed = ", ".join(others) or "none"
        raise CrosscheckError(f"pass sim=<name>: the run's sim={own} has other simulators {listed}")
    return others[0]


def other_sim_config(run_cfg: DictConfig, overrides: list[str]) -> DictConfig:
    """The other simulator's config: its defaults, the run's episode rules, then ``overrides``.

    Keys the two schemas share (goal, fall thresholds, servo gains, mass scale, friction,
    start posture, path rate, episode length) are copied from the run, so that only the
    engine differs; the time step stays the engine's own.
    """
    from gaitbench.config import compose

    for override in overrides:
        if not override.startswith(("sim=", "sim.")) or "=" not in override:
            raise CrosscheckError(f"{override!r}: only sim=<name> and sim.<key>=<value> allowed")
    chosen = [o for o in overrides if o.startswith("sim=")]
    target = chosen[-1].split("=", 1)[1] if chosen else other_sim(run_cfg.sim.plugin)
    if target == run_cfg.sim.plugin:
        raise CrosscheckError(f"sim={target} is the run's own simulator; pass another")
    explicit = {o.split("=", 1)[0] for o in overrides}
    try:
        defaults = compose([f"sim={target}"]).sim
        shared = [
            f"sim.{key}={json.dumps(run_cfg.sim[key])}"
            for key in defaults
            if key in run_cfg.sim and key not in ENGINE_KEYS and f"sim.{key}" not in explicit
        ]
        rest = [o for o in overrides if not o.startswith("sim=")]
        return compose([f"sim={target}", *shared, *rest]).sim
    except Exception as error:  # noqa: BLE001 - Hydra's errors name the bad option or key
        raise CrosscheckError(str(error).splitlines()[0]) from None


def _with_sim(run_cfg: DictConfig, sim_cfg: DictConfig) -> DictConfig:
    cfg = OmegaConf.to_container(run_cfg, resolve=True)
    cfg["sim"] = OmegaConf.to_container(sim_cfg, resolve=True)
    return OmegaConf.create(cfg)


def chromosome(best: dict, names: tuple[str, ...] | list[str]) -> np.ndarray:
    """The genes of ``best_chromosome.json`` in the gait model's gene order."""
    genes = best.get("genes", {})
    missing = [name for name in names if name not in genes]
    if missing:
        raise CrosscheckError(f"best_chromosome.json lacks genes {missing[:3]}")
    return np.array([float(genes[name]) for name in names])


def crosscheck(run_cfg: DictConfig, best: dict, overrides: list[str]) -> dict[str, Any]:
    """Evaluate ``best`` under the run's config and under the other simulator's."""
    from gaitbench.config import ConfigError, check_config
    from gaitbench.evaluation import EvaluationPipeline

    own = run_cfg.sim.plugin
    other_cfg = _with_sim(run_cfg, other_sim_config(run_cfg, overrides))
    other = other_cfg.sim.plugin
    configs = {own: run_cfg, other: other_cfg}
    evaluations, x = {}, None
    for sim, cfg in configs.items():
        try:
            check_config(cfg)
        except ConfigError as error:
            raise CrosscheckError(str(error)) from None
        pipeline = EvaluationPipeline(cfg)
        if x is None:
            x = chromosome(best, list(pipeline.gait.layout.names))
        evaluations[sim] = pipeline.evaluate(x)
    gap = {
        "fitness_gap": evaluations[other].fitness - evaluations[own].fitness,
        "distance_gap": evaluations[other].distance - evaluations[own].distance,
    }
    return {
        "own_sim": own,
        "other_sim": other,
        "recorded_fitness": best.get("fitness"),
        "evaluations": {sim: asdict(e) for sim, e in evaluations.items()},
        "sim_configs": {sim: OmegaConf.to_container(c.sim) for sim, c in configs.items()},
        **gap,
    }


def metrics(result: dict[str, Any]) -> dict[str, float]:
    """The metrics of one crosscheck, named by :mod:`gaitbench.results.schema`."""
    values = {}
    for sim, evaluation in result["evaluations"].items():
        for quantity in ("fitness", "distance", "lateral_drift"):
            values[schema.crosscheck_metric(sim, quantity)] = evaluation[quantity]
        values[schema.crosscheck_metric(sim, "fell")] = float(evaluation["termination"] == "fell")
    for gap in schema.CROSSCHECK_GAPS:
        values[schema.crosscheck_gap(gap)] = result[gap]
    return values


def main(argv: list[str] | None = None, store: RunStore | None = None) -> None:
    """``python -m gaitbench crosscheck``: exit 2 with one line on a user error."""
    from gaitbench.results.store import StoreError, command_store, load_best

    args = _parser().parse_args(argv)
    try:
        store = store or command_store(args.tracker, args.tracking_uri)
        with tempfile.TemporaryDirectory() as folder:
            run_cfg, best = load_best(store, args.run_id, Path(folder))
            result = crosscheck(run_cfg, best, args.overrides)
            store.log_metrics(args.run_id, metrics(result))
            artifact = Path(folder) / f"{result['other_sim']}.json"
            artifact.write_text(json.dumps(result, indent=1))
            store.log_artifacts(args.run_id, artifact, ARTIFACT_PATH)
    except (CrosscheckError, StoreError) as error:
        fail("crosscheck", error)
    own, other = result["own_sim"], result["other_sim"]
    print(f"run {args.run_id}: best chromosome in {own} and {other}")
    for sim in (own, other):
        e = result["evaluations"][sim]
        print(
            f"  {sim:<7} fitness {e['fitness']:.4f}  distance {e['distance']:+.3f} m  "
            f"drift {e['lateral_drift']:+.3f} m  {e['termination']}"
        )
    print(
        f"  gap ({other} - {own}): fitness {result['fitness_gap']:+.4f}, "
        f"distance {result['distance_gap']:+.3f} m; logged to the run as crosscheck_* metrics "
        f"and artifacts/{ARTIFACT_PATH}/{other}.json"
    )
