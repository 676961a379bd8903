"""Built-in plugin: the Drake simulator (``sim=drake``).

This module is the plugin: its hooks, each a visible ``@hookimpl`` function, and its two
factories. It stays light (no pydrake import) so that loading plugins, ``--help`` and config
composition do not pay for Drake: :func:`make_simulator` and :func:`make_recorder` import the
engine when a worker or a replay first needs it. The schema and its check are in :mod:`.config`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from gaitbench_plugins.drake.config import (
    CONTACT_MODELS,
    DISCRETE_SOLVERS,
    INTEGRATION_SCHEMES,
    LEGACY_VALUES,
    SERVO_DISCRETIZATIONS,
    SERVOS,
    DrakeEngineConfig,
    DrakeSimConfig,
    check_sim_config,
    check_symplectic_servo,
    default_sim_config,
    world_keys,
)

from gaitbench.api import (
    ConfigRegister,
    Register,
    check_simulator_config,
    hookimpl,
    upgrade_simulator_config,
)

if TYPE_CHECKING:
    from gaitbench_plugins.drake.recording import DrakeRecorder
    from gaitbench_plugins.drake.simulator import DrakeSimulator

__all__ = [
    "CONTACT_MODELS",
    "DISCRETE_SOLVERS",
    "INTEGRATION_SCHEMES",
    "LEGACY_VALUES",
    "SERVOS",
    "SERVO_DISCRETIZATIONS",
    "DrakeEngineConfig",
    "DrakeSimConfig",
    "check_sim_config",
    "check_symplectic_servo",
    "default_sim_config",
    "make_recorder",
    "make_simulator",
    "world_keys",
]


def make_simulator(sim_cfg: Any, meshcat: Any = None, log_states: bool = False) -> DrakeSimulator:
    """Build the Drake diagram once for this process (imports pydrake here, not at load).

    ``meshcat`` and ``log_states`` are for replays only (``gaitbench replay``): they add a
    visualizer and a log of the robot's state to the diagram.
    """
    from gaitbench_plugins.drake.simulator import drake_simulator

    return drake_simulator(sim_cfg, meshcat=meshcat, log_states=log_states)


def make_recorder(sim_cfg: Any, page: bool) -> DrakeRecorder:
    """A Drake simulator that also records (``gaitbench replay``): plugins/drake/recording.py."""
    from gaitbench_plugins.drake.recording import DrakeRecorder

    return DrakeRecorder(sim_cfg, page)


@hookimpl
def gaitbench_register_simulators(register: Register) -> None:
    register("drake", make_simulator)


@hookimpl
def gaitbench_register_recorders(register: Register) -> None:
    register("drake", make_recorder)


@hookimpl
def gaitbench_register_configs(register: ConfigRegister) -> None:
    register("sim", "drake_schema", DrakeSimConfig)


@hookimpl
def gaitbench_check_config(cfg: Any) -> None:
    """Check ``cfg.sim`` (and the worlds it is asked to apply) when ``sim=drake``."""
    check_simulator_config(cfg, "drake", check_sim_config, world_keys)


@hookimpl
def gaitbench_upgrade_run_config(cfg: Any) -> None:
    """Give a logged Drake run the values of the keys it predates (:data:`LEGACY_VALUES`)."""
    upgrade_simulator_config(cfg, "drake", LEGACY_VALUES)
