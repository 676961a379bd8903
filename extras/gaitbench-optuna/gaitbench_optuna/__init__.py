"""gaitbench plugin ``optimizer=optuna_tpe`` / ``optimizer=optuna_cmaes``: Optuna's samplers.

Light on purpose: optuna is imported when an optimiser is built.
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


SAMPLERS = ("tpe", "cmaes")


@dataclass
class OptunaConfig(OptimizerConfig):
    """An Optuna study driven by ask and tell, one trial per individual, minimising the
    negated fitness; each gene is a ``FloatDistribution`` over its bounds, named as the gene."""

    plugin: str = "optuna"
    name: str = "optuna_tpe"
    #: ``tpe`` (``TPESampler``) or ``cmaes`` (``CmaEsSampler``, lambda = ``pop_size``, mean
    #: at the box's centre; the initial population is in the study but not in its updates).
    sampler: str = ranged("tpe", choices=SAMPLERS)
    #: Optuna's storage: null keeps the study in memory (in the checkpoint, so a run resumes);
    #: an RDB URL (``sqlite:///optuna.db``) keeps it there, and such a run cannot resume.
    storage: str | None = None
    #: The study's name in ``storage``; null: ``gaitbench-<sampler>-seed<seed>-<random>``.
    study_name: str | None = None


@dataclass
class OptunaCmaesConfig(OptunaConfig):
    name: str = "optuna_cmaes"
    sampler: str = ranged("cmaes", choices=SAMPLERS)


def make_optuna(
    cfg: DictConfig, layout: GeneLayout, initial_population: FloatArray, seed: int
) -> Algorithm:
    """The factory registered as ``optuna``."""
    from gaitbench_optuna.algorithm import OptunaAlgorithm

    return OptunaAlgorithm(
        initial_population,
        int(cfg.pop_size),
        seed,
        names=layout.names,
        sampler=str(cfg.sampler),
        storage=cfg.storage,
        study_name=cfg.study_name,
    )


@hookimpl
def gaitbench_register_optimizers(register: Register) -> None:
    register("optuna", make_optuna)


@hookimpl
def gaitbench_register_configs(register: ConfigRegister) -> None:
    register("optimizer", "optuna_tpe", OptunaConfig)
    register("optimizer", "optuna_cmaes", OptunaCmaesConfig)
