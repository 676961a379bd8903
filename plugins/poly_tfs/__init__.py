"""Built-in plugin ``gait=poly_tfs``: the paper's polynomial + truncated-Fourier gait model.

This module is the plugin: its hooks, the factory and the schema's names (from
:mod:`.config`). Light on purpose: the model (numpy) and the fit (scipy, matplotlib) load when
the factory runs, not when the plugin manager imports this module.
"""

from __future__ import annotations

from typing import Any

from gaitbench_plugins.poly_tfs.config import (
    INIT_KINDS,
    PARAMETERISATIONS,
    BoundsConfig,
    InitConfig,
    PolyTfsConfig,
    check_gait_config,
    default_gait_config,
)
from omegaconf import DictConfig, OmegaConf

from gaitbench.hookspecs import hookimpl

__all__ = [
    "INIT_KINDS",
    "PARAMETERISATIONS",
    "BoundsConfig",
    "InitConfig",
    "PolyTfsConfig",
    "check_gait_config",
    "default_gait_config",
    "gaitbench_check_config",
    "gaitbench_register_configs",
    "gaitbench_register_gait_models",
    "make_gait_model",
]


def make_gait_model(gait_cfg: Any) -> Any:
    """Factory registered as ``poly_tfs``: a :class:`~.model.PolyTfsModel` for ``gait_cfg``."""
    from gaitbench_plugins.poly_tfs.model import PolyTfsModel

    if not isinstance(gait_cfg, DictConfig):
        gait_cfg = OmegaConf.structured(gait_cfg)
    return PolyTfsModel(gait_cfg)


@hookimpl
def gaitbench_register_gait_models(register: Any) -> None:
    register("poly_tfs", make_gait_model)


@hookimpl
def gaitbench_register_configs(register: Any) -> None:
    register("gait", "poly_tfs_schema", PolyTfsConfig)


@hookimpl
def gaitbench_check_config(cfg: Any) -> None:
    """Check ``cfg.gait`` when this gait model is selected."""
    if cfg.gait.plugin == "poly_tfs":
        check_gait_config(cfg)
