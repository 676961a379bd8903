"""Built-in plugin: the MuJoCo simulator (``sim=mujoco``), the same robot as ``sim=drake``.

Light on purpose (no mujoco import): :func:`make_simulator` imports ``simulator.py``, which
generates the MuJoCo model from the Drake plugin's URDF. See docs/mujoco.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from gaitbench_plugins.drake import STANDING_TORSO_HEIGHT, START_POSTURES

from gaitbench.hookspecs import hookimpl

if TYPE_CHECKING:
    from gaitbench_plugins.mujoco.simulator import MujocoSimulator

INTEGRATORS = ("implicitfast", "implicit", "euler")
CONES = ("pyramidal", "elliptic")


@dataclass
class MujocoSimConfig:
    """Settings of the MuJoCo simulator; keys shared with DrakeSimConfig mean the same there.

    The contact time constant of 5 ms (MuJoCo's default is 20 ms) is what keeps the feet from
    sinking and the robot from falling (docs/mujoco.md has the measurements).
    """

    plugin: str = "mujoco"
    #: Integration step (s); MuJoCo's PD is explicit in position, so it cannot be as large as
    #: Drake's implicit 8 ms.
    time_step: float = 0.001
    #: Contact softness: time constant (s) and damping ratio of MuJoCo's ``solref``.
    solref_timeconst: float = 0.005
    solref_dampratio: float = 1.0
    #: Friction cone: "pyramidal" (MuJoCo's default) or "elliptic" (Drake's exact cone).
    cone: str = "elliptic"
    #: "implicitfast" treats the servo damping implicitly (stable stiff kd), "implicit", "euler".
    integrator: str = "implicitfast"
    #: Coulomb friction of foot on ground (sliding only: no torsional or rolling friction).
    friction: float = 1.0
    goal_distance: float = 1.70
    max_seconds: float = 15.0
    fall_height: float = 0.20
    fall_tilt_deg: float = 45.0
    kp: float = 20.0
    kd: float = 0.5
    effort_limit: float = 2.5
    velocity_limit: float = 5.76
    mass_scale: float = 2.9 / 3.11
    start_posture: str = "first_knot"
    path_rate: float = 4.0


def check_sim_config(cfg: Any) -> None:
    """Reject settings that would make episodes meaningless, naming the key and what is allowed."""
    positive = (
        "time_step",
        "solref_timeconst",
        "solref_dampratio",
        "max_seconds",
        "goal_distance",
        "kp",
        "effort_limit",
        "velocity_limit",
        "mass_scale",
        "path_rate",
        "friction",
        "fall_height",
    )
    for key in positive:
        if not float(cfg[key]) > 0.0:
            raise ValueError(f"sim.{key} must be > 0, got {cfg[key]}")
    if not float(cfg.kd) >= 0.0:
        raise ValueError(f"sim.kd must be >= 0, got {cfg.kd}")
    if float(cfg.time_step) > 0.02:
        raise ValueError(f"sim.time_step must be in (0, 0.02] s, got {cfg.time_step}")
    # MuJoCo silently raises a time constant below two steps to two steps: refuse instead.
    if float(cfg.solref_timeconst) < 2 * float(cfg.time_step):
        raise ValueError(
            f"sim.solref_timeconst must be >= 2 * sim.time_step = {2 * float(cfg.time_step)} s, "
            f"got {cfg.solref_timeconst}"
        )
    if float(cfg.fall_height) >= STANDING_TORSO_HEIGHT:
        raise ValueError(
            f"sim.fall_height must be in (0, {STANDING_TORSO_HEIGHT}) m (below the standing "
            f"torso height), got {cfg.fall_height}"
        )
    if not 0.0 < float(cfg.fall_tilt_deg) <= 90.0:
        raise ValueError(f"sim.fall_tilt_deg must be in (0, 90], got {cfg.fall_tilt_deg}")
    choices = {"integrator": INTEGRATORS, "cone": CONES, "start_posture": START_POSTURES}
    for key, allowed in choices.items():
        if cfg[key] not in allowed:
            raise ValueError(f"sim.{key} must be one of {', '.join(allowed)}; got {cfg[key]!r}")


def default_sim_config(**overrides: Any) -> Any:
    """A structured (typed) DictConfig of the defaults, for scripts and tests without Hydra."""
    from omegaconf import OmegaConf

    cfg = OmegaConf.structured(MujocoSimConfig)
    for key, value in overrides.items():
        cfg[key] = value
    return cfg


def make_simulator(sim_cfg: Any) -> MujocoSimulator:
    """Compile the MuJoCo model once for this process (imports mujoco here, not at load)."""
    from gaitbench_plugins.mujoco.simulator import MujocoSimulator

    return MujocoSimulator(sim_cfg)


@hookimpl
def gaitbench_register_simulators(register: Callable[..., None]) -> None:
    register("mujoco", make_simulator)


@hookimpl
def gaitbench_register_configs(register: Callable[..., None]) -> None:
    register("sim", "mujoco_schema", MujocoSimConfig)


@hookimpl
def gaitbench_check_config(cfg: Any) -> None:
    """Check ``cfg.sim`` when the MuJoCo simulator is selected."""
    if cfg.sim.plugin == "mujoco":
        check_sim_config(cfg.sim)
