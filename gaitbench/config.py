"""Hydra composition: the top-level schema, and composing the app's config in code.

Each plugin group's options are YAML files in ``conf/<group>/`` that extend a
schema dataclass the plugin registers (``gaitbench_register_configs``), so Hydra
checks types (``optimizer.pop_size=abc`` fails) and unknown options fail with the
list of the valid ones (``optimizer=ga9``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import MISSING, DictConfig

from gaitbench.analysis.robustness import RobustnessConfig
from gaitbench.checks import ranged
from gaitbench.plugins import CONFIG_MODULE
from gaitbench.world import HeldOutConfig, WorldConfig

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

    name: str = "custom"
    #: The ladder of fitness values runtimes are measured to (report, export).
    targets: list[float] = field(default_factory=list)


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
    #: The robustness map of the best gait, drawn at the run's end when ``at_end`` is true.
    robustness: RobustnessConfig = field(default_factory=RobustnessConfig)
    #: MLflow run id or checkpoint path to continue from.
    resume: str | None = None
    #: Where checkpoints and per-run files go; ``null`` means Hydra's output directory.
    output_dir: str | None = None
    #: A run in which more than this share of the evaluations failed (or every one did) ends
    #: FAILED: its "best" would mean nothing.
    max_failed_share: float = ranged(0.5, gt=0, le=1)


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
    from omegaconf import OmegaConf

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
        return hydra_compose(config_name=CONFIG_NAME, overrides=list(overrides or []))


def upgraded_run_config(cfg: DictConfig) -> DictConfig:
    """A logged run's config with the keys it predates filled in as it ran (each plugin's
    ``gaitbench_upgrade_run_config``), so that replaying an old run simulates what it did."""
    from gaitbench.plugins import plugin_manager

    plugin_manager().hook.gaitbench_upgrade_run_config(cfg=cfg)
    return cfg
