"""Built-in plugin: the paper's GA-1..GA-4 as pymoo operator compositions, and pymoo baselines.

This module is the plugin: its hooks and factories, with the schemas and their check from
:mod:`.config`. It stays light (no pymoo at import time, as the plugin loader imports every
plugin before any run): the factories import :mod:`.algorithms` when an optimiser is built.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from gaitbench.hookspecs import hookimpl

if TYPE_CHECKING:
    from pymoo.core.algorithm import Algorithm

    from gaitbench.genome import GeneLayout

from gaitbench_plugins.genetic.config import (
    BASELINES,
    CROSSOVERS,
    DRAWS,
    DUPLICATES,
    GENE_KINDS,
    SELECTIONS,
    SURVIVALS,
    BaselineConfig,
    CrossoverConfig,
    GeneticConfig,
    MutationConfig,
    MutationScale,
    check_optimizer_config,
)

__all__ = [
    "BASELINES",
    "CROSSOVERS",
    "DRAWS",
    "DUPLICATES",
    "GENE_KINDS",
    "SELECTIONS",
    "SURVIVALS",
    "BaselineConfig",
    "CrossoverConfig",
    "GeneticConfig",
    "MutationConfig",
    "MutationScale",
    "check_optimizer_config",
    "gaitbench_check_config",
    "gaitbench_register_configs",
    "gaitbench_register_optimizers",
    "make_baseline",
    "make_genetic",
    "make_resample",
]


def make_genetic(
    cfg: Any, layout: GeneLayout, initial_population: np.ndarray, seed: int
) -> Algorithm:
    """Build GA-1..GA-4 (or any other composition of this plugin's operators)."""
    from gaitbench_plugins.genetic.algorithms import build_genetic

    return build_genetic(cfg, layout, initial_population, seed)


def make_baseline(
    cfg: Any, layout: GeneLayout, initial_population: np.ndarray, seed: int
) -> Algorithm:
    """Build the baseline named by ``cfg.plugin`` (one of :data:`BASELINES`)."""
    from gaitbench_plugins.genetic.algorithms import build_baseline

    return build_baseline(cfg, layout, initial_population, seed)


def make_resample(
    cfg: Any,
    layout: GeneLayout,
    initial_population: np.ndarray,
    seed: int,
    sample: Callable[[int, np.random.Generator], np.ndarray],
) -> Algorithm:
    """The null baseline: what selection and variation must beat. ``sample`` draws from the
    problem's initial distribution (the core passes it to factories that ask for it)."""
    from gaitbench_plugins.genetic.algorithms import build_resample

    return build_resample(cfg, layout, initial_population, seed, sample)


@hookimpl
def gaitbench_register_optimizers(register: Callable[..., None]) -> None:
    register("genetic", make_genetic)
    for name in BASELINES:
        register(name, make_resample if name == "resample" else make_baseline)


@hookimpl
def gaitbench_check_config(cfg: Any) -> None:
    """Check ``cfg.optimizer`` when one of this plugin's optimisers is selected."""
    optimizer = cfg.get("optimizer") if hasattr(cfg, "get") else None
    if optimizer is not None and optimizer.get("plugin") in ("genetic", *BASELINES):
        check_optimizer_config(optimizer)


@hookimpl
def gaitbench_register_configs(register: Callable[..., None]) -> None:
    register("optimizer", "genetic_schema", GeneticConfig)
    register("optimizer", "baseline_schema", BaselineConfig)
