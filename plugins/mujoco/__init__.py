"""Built-in plugin: the MuJoCo simulator (``sim=mujoco``), the same robot as ``sim=drake``.

This module is the plugin: its hooks, each a visible ``@hookimpl`` function, and the factory.
Light on purpose (no mujoco import): :func:`make_simulator` imports ``simulator.py``, which
generates the MuJoCo model from the robot's URDF; the schema and its check are in
:mod:`.config`. See docs/mujoco.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from gaitbench_plugins.mujoco.config import (
    BARE_SERVO_MAX_STEP,
    CONES,
    INTEGRATORS,
    LEGACY_VALUES,
    MujocoEngineConfig,
    MujocoSimConfig,
    check_sim_config,
    default_sim_config,
)

from gaitbench.api import (
    ConfigRegister,
    Register,
    check_simulator_config,
    hookimpl,
    upgrade_simulator_config,
)
from gaitbench.world import WORLD_KEYS

if TYPE_CHECKING:
    from gaitbench_plugins.mujoco.simulator import MujocoSimulator

__all__ = [
    "BARE_SERVO_MAX_STEP",
    "CONES",
    "INTEGRATORS",
    "LEGACY_VALUES",
    "MujocoEngineConfig",
    "MujocoSimConfig",
    "check_sim_config",
    "default_sim_config",
    "make_simulator",
]


def make_simulator(sim_cfg: Any) -> MujocoSimulator:
    """Compile the MuJoCo model once for this process (imports mujoco here, not at load)."""
    from gaitbench_plugins.mujoco.simulator import MujocoSimulator

    return MujocoSimulator(sim_cfg)


@hookimpl
def gaitbench_register_simulators(register: Register) -> None:
    register("mujoco", make_simulator)


@hookimpl
def gaitbench_register_configs(register: ConfigRegister) -> None:
    register("sim", "mujoco_schema", MujocoSimConfig)


@hookimpl
def gaitbench_check_config(cfg: Any) -> None:
    """Check ``cfg.sim`` when ``sim=mujoco``; MuJoCo applies every world key."""
    check_simulator_config(cfg, "mujoco", check_sim_config, WORLD_KEYS)


@hookimpl
def gaitbench_upgrade_run_config(cfg: Any) -> None:
    """Give a logged MuJoCo run the values of the keys it predates (:data:`LEGACY_VALUES`)."""
    upgrade_simulator_config(cfg, "mujoco", LEGACY_VALUES)
