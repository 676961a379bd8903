"""Built-in plugin: the Drake simulator (``sim=drake``).

This module stays light (no pydrake import) so that loading plugins, ``--help`` and
config composition do not pay for Drake; :func:`make_simulator` imports it lazily.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from gaitbench.hookspecs import hookimpl

if TYPE_CHECKING:
    from gaitbench_plugins.drake.simulator import DrakeSimulator

#: Torso-origin height above the soles with straight legs (darwin-op.md): no fall threshold
#: can lie above it.
STANDING_TORSO_HEIGHT = 0.3417

CONTACT_MODELS = ("point", "hydroelastic")
DISCRETE_SOLVERS = ("sap",)
START_POSTURES = ("first_knot", "walk_ready")


@dataclass
class DrakeSimConfig:
    """Settings of the Drake simulator; the defaults were chosen by measurement (docs/simulator.md).

    ``time_step`` 8 ms (SAP, ``near_rigid_threshold`` 0): against a 4x smaller step it agrees
    on fall/no-fall for 19 of 21 gaits and on distance within 1.2 %; 6 ms was no better.
    """

    plugin: str = "drake"
    #: Discrete plant period (s).
    time_step: float = 0.008
    #: "point" (4 corner spheres per foot on a half-space) or "hydroelastic" (with fallback).
    contact_model: str = "point"
    discrete_solver: str = "sap"
    #: MultibodyPlantConfig.sap_near_rigid_threshold; 0 keeps large steps from softening contact.
    near_rigid_threshold: float = 0.0
    #: Coulomb friction of foot on ground (static = dynamic).
    friction: float = 1.0
    #: Forward base displacement (m) that ends the episode with "goal" (the paper's 1.70 m).
    goal_distance: float = 1.70
    max_seconds: float = 15.0
    #: The episode ends with "fell" when the torso origin drops below this height (m) ...
    fall_height: float = 0.20
    #: ... or the torso's z axis tilts more than this from vertical (deg).
    fall_tilt_deg: float = 45.0
    #: Servo position gain (N·m/rad) and velocity gain (N·m·s/rad), Drake's built-in PD.
    kp: float = 20.0
    kd: float = 0.5
    #: Servo torque clamp (N·m): MX-28 stall torque at 12 V.
    effort_limit: float = 2.5
    #: Commanded joint speeds are clipped to this (rad/s): MX-28 no-load speed at 12 V.
    velocity_limit: float = 5.76
    #: Every link mass and inertia is multiplied by this: the source URDF totals 3.11 kg, the
    #: robot is usually quoted at 2.9 kg.
    mass_scale: float = 2.9 / 3.11
    #: "first_knot": start in the trajectory's first commanded posture, so the robot starts
    #: exactly where the gait begins; "walk_ready": the walking engine's ready posture.
    start_posture: str = "first_knot"
    #: Base path samples per second (the Episode's coarse ``base_path``).
    path_rate: float = 4.0


def check_sim_config(cfg: Any) -> None:
    """Reject settings that would make episodes meaningless, naming the key and what is allowed."""
    positive = (
        "time_step",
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
    for key in ("kd", "near_rigid_threshold"):
        if not float(cfg[key]) >= 0.0:
            raise ValueError(f"sim.{key} must be >= 0, got {cfg[key]}")
    if float(cfg.time_step) > 0.02:
        raise ValueError(f"sim.time_step must be in (0, 0.02] s, got {cfg.time_step}")
    if float(cfg.near_rigid_threshold) > 1.0:
        raise ValueError(
            f"sim.near_rigid_threshold must be in [0, 1], got {cfg.near_rigid_threshold}"
        )
    if float(cfg.fall_height) >= STANDING_TORSO_HEIGHT:
        raise ValueError(
            f"sim.fall_height must be in (0, {STANDING_TORSO_HEIGHT}) m (below the standing "
            f"torso height), got {cfg.fall_height}"
        )
    if not 0.0 < float(cfg.fall_tilt_deg) <= 90.0:
        raise ValueError(f"sim.fall_tilt_deg must be in (0, 90], got {cfg.fall_tilt_deg}")
    choices = {
        "contact_model": CONTACT_MODELS,
        "discrete_solver": DISCRETE_SOLVERS,
        "start_posture": START_POSTURES,
    }
    for key, allowed in choices.items():
        if cfg[key] not in allowed:
            raise ValueError(f"sim.{key} must be one of {', '.join(allowed)}; got {cfg[key]!r}")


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
