"""Hydra composition: the top-level schema, composing the app's config in code, and checking a
composed config before anything runs (:func:`check_config`, :class:`ConfigError`).

Each plugin group's options are YAML files in ``conf/<group>/`` that extend a
schema dataclass the plugin registers (``gaitbench_register_configs``), so Hydra
checks types (``optimizer.pop_size=abc`` fails) and unknown options fail with the
list of the valid ones (``optimizer=ga9``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from omegaconf import MISSING, DictConfig, OmegaConf, open_dict

from gaitbench import plugins, robustness
from gaitbench.checks import check_section, ranged
from gaitbench.plugins import CONFIG_MODULE
from gaitbench.robustness import RobustnessConfig
from gaitbench.world import (
    HeldOutConfig,
    WorldConfig,
    check_held_out,
    check_world,
    held_out_section,
    world_section,
)

CONFIG_NAME = "config"


@dataclass
class BudgetConfig:
    """What every optimiser compared on a problem gets, counted in evaluations (COCO's unit)."""

    #: Evaluations asked for, cached duplicates included, whatever the population size; the
    #: last generation is cut short if it does not fit. ``optimizer.generations``, if set,
    #: replaces it with ``pop_size x generations`` (the run's summary says so); it is checked
    #: even then, so that a value the user typed is never silently ignored.
    evaluations: int | None = ranged(None, ge=1)
    #: A fixed-target run: stop after the generation whose best-so-far reaches this fitness.
    target: float | None = None


@dataclass
class ProblemConfig:
    """Which problem a run solves (``conf/problem/``); ``seed`` is its instance."""

    #: The problem's name, which the report and the archive group runs by.
    name: str = "custom"
    #: The ladder of fitness values runtimes are measured to (report, export).
    targets: list[float] = field(default_factory=list)


@dataclass
class FinishConfig:
    """The ``finish`` section: which steps of a finished run's end stage run
    (:mod:`gaitbench.finish`). The true value's switch is ``sim.final_time_step`` (null: off),
    its worlds ``final.*``: they say how a result is scored, and archives and ``rescore`` read
    them there."""

    #: Map the best gait and the reference over the ``robustness`` grid on the run's own
    #: evaluator, logging the CSV, the figures and the survival metrics (docs/worlds.md).
    robustness_map: bool = False
    #: Which runs draw their pictures (convergence.png, best_step.png, the replay's):
    #: ``single_runs`` skips them in the jobs of a multirun, where they cost more than the rest
    #: of a short job's bookkeeping and the sweep's report draws the comparison; ``replay <run
    #: id>`` draws any run's on demand (docs/performance.md, "Per-job cost").
    figures: str = ranged("single_runs", choices=("always", "single_runs", "never"))
    #: Replay the best individual and log its filmstrip and torso path under ``replay/``
    #: (~100 kB, about a second; docs/replay.md); needs a simulator that records.
    replay: bool = True
    #: Also log the Meshcat page, replay.html: 3.2 MB per run, nearly all of it the same
    #: library code; ``python -m gaitbench replay <run id>`` renders it on demand instead.
    replay_html: bool = False


#: Keys that moved into ``finish``: the old name -> the new one. A command line or a logged
#: run's config that still sets one gets it under its new name.
MOVED_KEYS = {
    "tracker.log_replay": "finish.replay",
    "tracker.replay_html": "finish.replay_html",
    "tracker.figures": "finish.figures",
    "robustness.at_end": "finish.robustness_map",
}


@dataclass
class GaitbenchConfig:
    """The top level: one option from every plugin group, a seed, and an optional resume."""

    #: numpy's generators take no negative seed.
    seed: int = ranged(0, ge=0)
    sim: Any = MISSING
    gait: Any = MISSING
    fitness: Any = MISSING
    optimizer: Any = MISSING
    evaluator: Any = MISSING
    tracker: Any = MISSING
    problem: ProblemConfig = field(default_factory=ProblemConfig)
    budget: BudgetConfig = field(default_factory=BudgetConfig)
    #: The worlds every evaluation's episodes run in (``conf/world/``, docs/worlds.md).
    world: WorldConfig = field(default_factory=WorldConfig)
    #: The held-out worlds of the true value scored at the run's end (``sim.final_time_step``).
    final: HeldOutConfig = field(default_factory=HeldOutConfig)
    #: The grid of the robustness map (``finish.robustness_map``, the ``robustness`` command).
    robustness: RobustnessConfig = field(default_factory=RobustnessConfig)
    #: The steps of the run's end stage.
    finish: FinishConfig = field(default_factory=FinishConfig)
    #: MLflow run id or checkpoint path to continue from.
    resume: str | None = None
    #: Where checkpoints and per-run files go; ``null`` means Hydra's output directory.
    output_dir: str | None = None
    #: A run in which more than this share of the evaluations failed (or every one did) ends
    #: FAILED: its "best" would mean nothing.
    max_failed_share: float = ranged(0.5, gt=0, le=1)


class ConfigError(ValueError):
    """A user error in the config: reported without a traceback, exit status 2."""


def evaluation_budget(cfg: DictConfig) -> int:
    """Evaluations the run may ask for: ``pop_size x optimizer.generations`` when that is
    set (the paper's way of stating it), else ``budget.evaluations``."""
    generations = cfg.optimizer.get("generations")
    if generations is not None:
        return int(cfg.optimizer.pop_size) * int(generations)
    if cfg.budget.evaluations is None:
        raise ConfigError("budget.evaluations=None: set it, or optimizer.generations")
    return int(cfg.budget.evaluations)


def finish_section(cfg: DictConfig) -> DictConfig:
    """``cfg.finish`` over its defaults: a run configured before the section existed (a
    checkpoint, an old store's config) gets them."""
    return OmegaConf.merge(OmegaConf.structured(FinishConfig), cfg.get("finish") or {})


def moved_overrides(overrides: list[str]) -> tuple[list[str], list[str]]:
    """``overrides`` with each key that moved (:data:`MOVED_KEYS`) under its new name, so that
    commands published before the move run as they did, and a one-line note per moved key."""
    renamed, notes = [], []
    for override in overrides:
        key, sep, value = override.lstrip("+~").partition("=")
        if sep and key in MOVED_KEYS:
            deleted = "~" if override.startswith("~") else ""
            renamed.append(f"{deleted}{MOVED_KEYS[key]}={value}")
            notes.append(f"{key} is now {MOVED_KEYS[key]}")
        else:
            renamed.append(override)
    return renamed, notes


def move_keys(cfg: DictConfig) -> None:
    """Move, in place, the keys of a logged run's config that moved (:data:`MOVED_KEYS`) to
    where they are now, keeping their values."""
    for old, new in MOVED_KEYS.items():
        section, _, key = old.partition(".")
        node = cfg.get(section)
        if isinstance(node, DictConfig) and key in node:
            with open_dict(cfg), open_dict(node):
                OmegaConf.update(cfg, new, node.pop(key), force_add=True)


def check_budget(cfg: DictConfig) -> None:
    budget = evaluation_budget(cfg)
    if budget < 1:
        raise ConfigError(f"budget.evaluations={budget} is out of range; allowed: an integer >= 1")
    target = cfg.budget.target
    if target is not None and not np.isfinite(float(target)):
        raise ConfigError(f"budget.target={target} is out of range; allowed: a finite number")
    targets = list(cfg.problem.targets)
    if not all(np.isfinite(float(t)) for t in targets) or targets != sorted(set(targets)):
        raise ConfigError(
            f"problem.targets={targets} is out of range; allowed: finite, increasing numbers"
        )


def check_config(cfg: DictConfig) -> None:
    """Every plugin validates its part of the config; the first problem is a ConfigError.

    First the installation (no plugin left out), then the plugin names, then every key against
    its schema's declared range (:func:`gaitbench.checks.check_section`), then the plugins'
    own cross-key checks.
    """
    problems = plugins.problems()
    if problems:
        raise ConfigError("; ".join(problems))
    registry = plugins.registry()
    for kind, key in (
        ("simulator", "sim"),
        ("gait_model", "gait"),
        ("fitness", "fitness"),
        ("optimizer", "optimizer"),
        ("evaluator", "evaluator"),
        ("tracker", "tracker"),
    ):
        try:
            registry.get(kind, cfg[key].plugin)
        except plugins.PluginError as error:
            raise ConfigError(f"{key}.plugin: {error}") from None
    try:
        check_section("", cfg)
        check_world(world_section(cfg), float(cfg.sim.max_seconds))
        check_held_out(held_out_section(cfg))
        if cfg.get("robustness") is not None:  # the push's end matters only if it runs
            mapped = finish_section(cfg).robustness_map
            episode = float(cfg.sim.max_seconds) if mapped else math.inf
            robustness.check_grid(robustness.grid_of(cfg.robustness), episode)
        plugins.plugin_manager().hook.gaitbench_check_config(cfg=cfg)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    check_budget(cfg)


#: Schema nodes (``genetic_schema``, ...) are stored beside the options that extend them; they
#: are not options, so ``--help`` does not offer them.
SCHEMA_SUFFIX = "_schema"


def help_option_listing() -> str:
    """``--help``'s "group: option, ..." lines, without the schema nodes: the
    ``${gaitbench_options:}`` resolver of ``hydra.help.template`` (conf/config.yaml), since
    Hydra's own ``$APP_CONFIG_GROUPS`` lists every node of a group."""
    from hydra.core.global_hydra import GlobalHydra

    loader = GlobalHydra.instance().config_loader()
    lines = []
    for group in sorted(loader.list_groups("")):
        options = [o for o in loader.get_group_options(group) if not o.endswith(SCHEMA_SUFFIX)]
        if group != "hydra" and options:
            lines.append(f"{group}: {', '.join(sorted(options))}")
    return "\n".join(lines)


def register_schemas() -> None:
    """Store the top-level schema and every plugin's options in Hydra's ConfigStore."""
    from hydra.core.config_store import ConfigStore

    from gaitbench.plugins import plugin_manager, register_configs

    OmegaConf.register_new_resolver("gaitbench_options", help_option_listing, replace=True)

    ConfigStore.instance().store(
        name="gaitbench_schema", node=GaitbenchConfig, provider="gaitbench"
    )
    # Hydra's basic sweeper composing each job once (hydra_plugins/gaitbench_sweeper), registered
    # by hand: Hydra's scan of `hydra_plugins` does not see an editable install's modules. The
    # scan runs first, since it re-executes Hydra's BasicSweeper module, which the sweeper extends.
    from hydra.core.plugins import Plugins

    hydra_plugins = Plugins.instance()
    from hydra_plugins.gaitbench_sweeper import GaitbenchSweeper

    hydra_plugins.register(GaitbenchSweeper)
    ConfigStore.instance().store(
        group="hydra/sweeper",
        name="gaitbench",
        node={
            "_target_": f"{GaitbenchSweeper.__module__}.{GaitbenchSweeper.__name__}",
            "max_batch_size": None,
            "params": None,
            "skip_finished": None,
        },
        provider="gaitbench",
    )
    register_configs(plugin_manager())


def compose(overrides: list[str] | None = None) -> DictConfig:
    """Compose the app's config as ``python -m gaitbench`` would, for tests and scripts."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    register_schemas()
    GlobalHydra.instance().clear()
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        renamed, _ = moved_overrides(list(overrides or []))
        return hydra_compose(config_name=CONFIG_NAME, overrides=renamed)


def upgraded_run_config(cfg: DictConfig) -> DictConfig:
    """A logged run's config with the keys it predates filled in as it ran (each plugin's
    ``gaitbench_upgrade_run_config``), so that replaying an old run simulates what it did."""
    from gaitbench.plugins import plugin_manager

    move_keys(cfg)
    plugin_manager().hook.gaitbench_upgrade_run_config(cfg=cfg)
    return cfg
