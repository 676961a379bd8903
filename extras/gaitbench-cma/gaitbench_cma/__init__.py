"""gaitbench plugin ``optimizer=cma_bipop``: pycma's CMA-ES with BIPOP (or IPOP) restarts.

Light on purpose (the plugin loader imports it before ``--help``): ``cma`` is imported when an
optimiser is built.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from omegaconf import DictConfig

from gaitbench.api import (
    ConfigRegister,
    FloatArray,
    GeneLayout,
    OptimizerConfig,
    Register,
    hookimpl,
)
from gaitbench.checks import ranged

if TYPE_CHECKING:
    from gaitbench.api import Algorithm  # pymoo: imported only when an optimiser is built


@dataclass
class CmaBipopConfig(OptimizerConfig):
    """``optimizer=cma_bipop``: restarts around ``cma.CMAEvolutionStrategy`` as ``cma.fmin2``
    schedules them (docs/plugins.md, "The optimiser libraries")."""

    plugin: str = "cma_bipop"
    name: str = "cma_bipop"
    #: The first run's lambda; every lambda is a multiple of it (one core batch per chunk).
    pop_size: int = ranged(20, ge=2)
    #: The restarts' initial step size as a share of each gene's bound width (cma works in the
    #: unit box); the first run's is generation 1's spread (docs/optimizers.md, "Priors").
    sigma0: float = ranged(0.2, gt=0, le=1)
    #: Restarts with a larger population (``cma.fmin2``'s ``restarts``); small-population
    #: restarts of BIPOP do not count.
    restarts: int = ranged(9, ge=0)
    #: BIPOP (interleaved small-population runs) if true, else IPOP.
    bipop: bool = True
    #: Population growth factor per large restart (``cma.fmin2``'s ``incpopsize``).
    incpopsize: int = ranged(2, ge=1)


def make_cma_bipop(
    cfg: DictConfig, layout: GeneLayout, initial_population: FloatArray, seed: int
) -> Algorithm:
    """The factory registered as ``cma_bipop``."""
    from gaitbench_cma.algorithm import BipopCMA

    return BipopCMA(
        initial_population,
        pop_size=int(cfg.pop_size),
        seed=seed,
        sigma0=float(cfg.sigma0),
        restarts=int(cfg.restarts),
        bipop=bool(cfg.bipop),
        incpopsize=int(cfg.incpopsize),
    )


@hookimpl
def gaitbench_register_optimizers(register: Register) -> None:
    register("cma_bipop", make_cma_bipop)


@hookimpl
def gaitbench_register_configs(register: ConfigRegister) -> None:
    register("optimizer", "cma_bipop", CmaBipopConfig)
