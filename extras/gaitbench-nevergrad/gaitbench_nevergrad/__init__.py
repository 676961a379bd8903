"""gaitbench plugin ``optimizer=nevergrad``: any registered Nevergrad optimiser, by name.

Light on purpose (importing nevergrad takes seconds): it is imported when an optimiser is built
or when a config that selects it is checked.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from omegaconf import DictConfig

from gaitbench.api import (
    ConfigRegister,
    FloatArray,
    GeneLayout,
    OptimizerConfig,
    Register,
    hookimpl,
)

if TYPE_CHECKING:
    from gaitbench.api import Algorithm  # pymoo: imported only when an optimiser is built


@dataclass
class NevergradConfig(OptimizerConfig):
    """``optimizer=nevergrad optimizer.method=NGOpt``: ``method`` is a key of
    ``nevergrad.optimizers.registry``; it is told the run's exact evaluation budget and
    ``num_workers = pop_size``."""

    plugin: str = "nevergrad"
    name: str = "nevergrad"
    #: The Nevergrad optimiser: a key of ``nevergrad.optimizers.registry`` (``NGOpt``,
    #: ``TwoPointsDE``, ``CMA``, ...).
    method: str = "NGOpt"


def check_method(method: str) -> None:
    """Raise ValueError unless ``method`` names a registered Nevergrad optimiser."""
    import nevergrad as ng

    registry = ng.optimizers.registry
    if method not in registry:
        guess = difflib.get_close_matches(method, list(registry), n=3)
        hint = f"; did you mean {', '.join(guess)}?" if guess else ""
        raise ValueError(
            f"optimizer.method={method!r} is not a Nevergrad optimiser ({len(registry)} are "
            f"registered: sorted(nevergrad.optimizers.registry)){hint}"
        )


def make_nevergrad(
    cfg: DictConfig, layout: GeneLayout, initial_population: FloatArray, seed: int, budget: int
) -> Algorithm:
    """The factory registered as ``nevergrad``; the core passes ``budget`` because it asks."""
    from gaitbench_nevergrad.algorithm import NevergradAlgorithm

    check_method(str(cfg.method))
    return NevergradAlgorithm(
        initial_population, int(cfg.pop_size), seed, method=str(cfg.method), budget=budget
    )


@hookimpl
def gaitbench_register_optimizers(register: Register) -> None:
    register("nevergrad", make_nevergrad)


@hookimpl
def gaitbench_register_configs(register: ConfigRegister) -> None:
    register("optimizer", "nevergrad", NevergradConfig)


@hookimpl
def gaitbench_check_config(cfg: Any) -> None:
    """Refuse an unknown ``optimizer.method`` before anything runs."""
    if cfg.optimizer.plugin == "nevergrad":
        check_method(str(cfg.optimizer.method))
