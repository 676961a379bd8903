"""Built-in plugin: the Drake simulator (``sim=drake``).

This module stays light (no pydrake import) so that loading plugins, ``--help`` and
config composition do not pay for Drake; :func:`make_simulator` imports it lazily.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from gaitbench.hookspecs import hookimpl
from gaitbench.supervisor import (
    SharedSimConfig,
    check_choices,
    check_positive,
    check_shared_sim_config,
)

if TYPE_CHECKING:
    from gaitbench_plugins.drake.simulator import DrakeSimulator

CONTACT_MODELS = ("point", "hydroelastic")
DISCRETE_SOLVERS = ("sap",)


@dataclass
class DrakeEngineConfig:
    """Drake's own settings, apart from the shared ones so that they come first in the config."""

    plugin: str = "drake"
    #: Discrete plant period (s).
    time_step: float = 0.008
    #: "point" (4 corner spheres per foot on a half-space) or "hydroelastic" (with fallback).
    contact_model: str = "point"
    discrete_solver: str = "sap"
    #: MultibodyPlantConfig.sap_near_rigid_threshold; 0 keeps large steps from softening contact.
    near_rigid_threshold: float = 0.0


@dataclass
class DrakeSimConfig(SharedSimConfig, DrakeEngineConfig):
    """Settings of the Drake simulator; the defaults were chosen by measurement (docs/simulator.md).

    ``time_step`` 8 ms (SAP, ``near_rigid_threshold`` 0): against a 4x smaller step it agrees
    on fall/no-fall for 19 of 21 gaits and on distance within 1.2 %; 6 ms was no better.
    The servo gains are Drake's built-in PD. Dataclass fields follow the bases from right to
    left: Drake's keys, then the shared ones, the order of conf/sim/drake.yaml.
    """


def check_sim_config(cfg: Any) -> None:
    """Reject settings that would make episodes meaningless, naming the key and what is allowed."""
    check_shared_sim_config(cfg)
    check_positive(cfg, ("time_step",))
    if not float(cfg.near_rigid_threshold) >= 0.0:
        raise ValueError(f"sim.near_rigid_threshold must be >= 0, got {cfg.near_rigid_threshold}")
    if float(cfg.time_step) > 0.02:
        raise ValueError(f"sim.time_step must be in (0, 0.02] s, got {cfg.time_step}")
    if float(cfg.near_rigid_threshold) > 1.0:
        raise ValueError(
            f"sim.near_rigid_threshold must be in [0, 1], got {cfg.near_rigid_threshold}"
        )
    check_choices(cfg, {"contact_model": CONTACT_MODELS, "discrete_solver": DISCRETE_SOLVERS})


def default_sim_config(**overrides: Any) -> Any:
    """A structured (typed) DictConfig of the defaults, for scripts and tests without Hydra."""
    from omegaconf import OmegaConf

    cfg = OmegaConf.structured(DrakeSimConfig)
    for key, value in overrides.items():
        cfg[key] = value
    return cfg


def make_simulator(sim_cfg: Any, meshcat: Any = None) -> DrakeSimulator:
    """Build the Drake diagram once for this process (imports pydrake here, not at load).

    ``meshcat`` is for replays only (``gaitbench replay``): it adds a visualizer to the diagram.
    """
    from gaitbench_plugins.drake.simulator import DrakeSimulator

    return DrakeSimulator(sim_cfg, meshcat=meshcat)


@hookimpl
def gaitbench_register_simulators(register: Callable[..., None]) -> None:
    register("drake", make_simulator)


@hookimpl
def gaitbench_register_configs(register: Callable[..., None]) -> None:
    register("sim", "drake_schema", DrakeSimConfig)


@hookimpl
def gaitbench_check_config(cfg: Any) -> None:
    """Check ``cfg.sim`` when the Drake simulator is selected."""
    if cfg.sim.plugin == "drake":
        check_sim_config(cfg.sim)
