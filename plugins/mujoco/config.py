"""The MuJoCo simulator's schema (``sim/mujoco_schema``) and its check: no mujoco import, so
the plugin module and the simulator both read it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from gaitbench.api import (
    SharedSimConfig,
    check_choices,
    check_positive,
    check_shared_sim_config,
    check_time_step,
)
from gaitbench.checks import experimental
from gaitbench.simulation import structured_config

INTEGRATORS = ("implicitfast", "implicit", "euler")
CONES = ("pyramidal", "elliptic")
#: What runs logged before these keys existed (the servo armature) simulated with.
LEGACY_VALUES = {"armature": 0.0}
#: Without the servo armature MuJoCo's explicit servo spring on the light distal links is
#: unstable beyond this step (s): the reference walk falls at 2 ms (docs/mujoco.md).
BARE_SERVO_MAX_STEP = 0.001


@dataclass
class MujocoEngineConfig:
    """MuJoCo's own settings, apart from the shared ones so that they come first in the config."""

    plugin: str = "mujoco"
    #: Integration step (s). MuJoCo's PD is explicit in position: stable only while the step is
    #: below 2 sqrt(joint inertia / kp), which the servo armature alone puts at 26 ms.
    time_step: float = 0.002
    #: Contact softness: the time constant (s) of MuJoCo's ``solref``.
    solref_timeconst: float = experimental(0.005)
    #: Contact softness: the damping ratio of MuJoCo's ``solref`` (1: critically damped).
    solref_dampratio: float = experimental(1.0)
    #: Friction cone: "pyramidal" (MuJoCo's default) or "elliptic" (Drake's exact cone).
    cone: str = experimental("elliptic")
    #: "implicitfast" treats the servo damping implicitly (stable stiff kd), "implicit", "euler".
    integrator: str = experimental("implicitfast")


@dataclass
class MujocoSimConfig(SharedSimConfig, MujocoEngineConfig):
    """Settings of the MuJoCo simulator; the shared keys mean the same as in DrakeSimConfig.

    The contact time constant of 5 ms (MuJoCo's default is 20 ms) is what keeps the feet from
    sinking and the robot from falling (docs/mujoco.md has the measurements). ``friction`` is
    sliding only: no torsional or rolling friction. Dataclass fields follow the bases from right
    to left: MuJoCo's keys, then the shared ones, the order of conf/sim/mujoco.yaml.

    ``final_time_step`` 2 ms, MuJoCo's own step: the true value is scored there
    (docs/simulator.md, "The true value").
    """

    #: Restated: the base :class:`gaitbench.api.SimulatorConfig` leaves it to each engine.
    plugin: str = "mujoco"
    final_time_step: float | None = 0.002


def check_sim_config(cfg: Any) -> None:
    """Reject settings that would make episodes meaningless, naming the key and what is allowed."""
    check_shared_sim_config(cfg)
    check_time_step(cfg)
    check_positive(cfg, ("solref_timeconst", "solref_dampratio"))
    # MuJoCo silently raises a time constant below two steps to two steps: refuse instead.
    if float(cfg.solref_timeconst) < 2 * float(cfg.time_step):
        raise ValueError(
            f"sim.solref_timeconst must be >= 2 * sim.time_step = {2 * float(cfg.time_step)} s, "
            f"got {cfg.solref_timeconst}"
        )
    check_choices(cfg, {"integrator": INTEGRATORS, "cone": CONES})
    if float(cfg.armature) == 0.0 and float(cfg.time_step) > BARE_SERVO_MAX_STEP:
        raise ValueError(
            f"sim.time_step must be <= {BARE_SERVO_MAX_STEP} s with sim.armature=0 (the bare "
            f"servo is unstable at larger steps), got {cfg.time_step}"
        )


def default_sim_config(**overrides: Any) -> Any:
    """MuJoCo's defaults as a typed DictConfig, for scripts and tests without Hydra."""
    return structured_config(MujocoSimConfig, **overrides)
