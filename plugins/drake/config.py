"""The Drake simulator's schema (``sim/drake_schema``), its check and what it applies: no
pydrake, so the plugin module and the simulator both read it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from gaitbench.api import SharedSimConfig, check_choices, check_shared_sim_config, check_time_step
from gaitbench.checks import experimental
from gaitbench.simulation import structured_config
from gaitbench.world import WORLD_KEYS

CONTACT_MODELS = ("point", "hydroelastic")
DISCRETE_SOLVERS = ("sap",)
SERVO_DISCRETIZATIONS = ("symplectic", "backward_euler")
SERVOS = ("pd_constraint", "spring_damper")
INTEGRATION_SCHEMES = ("discrete", "cenic")
#: What runs logged before these keys existed (the servo armature and step) simulated with.
LEGACY_VALUES = {
    "armature": 0.0,
    "servo_discretization": "backward_euler",
    "servo": "pd_constraint",
    "integration_scheme": "discrete",
    "point_contact_stiffness": None,
    "hunt_crossley_dissipation": None,
}


@dataclass
class DrakeEngineConfig:
    """Drake's own settings, apart from the shared ones so that they come first in the config."""

    plugin: str = "drake"
    #: Discrete plant period (s).
    time_step: float = 0.008
    #: "point" (4 corner spheres per foot on a half-space) or "hydroelastic" (with fallback).
    contact_model: str = experimental("point")
    #: MultibodyPlantConfig.discrete_contact_approximation; only "sap" (the convex SAP solver,
    #: which the servo law is written for) is allowed.
    discrete_solver: str = experimental("sap")
    #: MultibodyPlantConfig.sap_near_rigid_threshold; 0 keeps large steps from softening contact.
    near_rigid_threshold: float = experimental(0.0)
    #: How the servo law is stepped. "symplectic": SAP gets kd - kp * time_step and targets one
    #: step ahead, so its implicit PD is the continuous law with position at the step's start
    #: and velocity at its end (MuJoCo's implicitfast does the same). "backward_euler": Drake's
    #: PD as is, which adds kp * time_step of numerical damping (+32 % at 8 ms).
    servo_discretization: str = experimental("symplectic")
    #: Drake's own info and warning lines ("Meshcat listening for connections at ...", "Rigid
    #: (non-deformable) half spaces are not currently supported for deformable contact"); off,
    #: only its errors reach the terminal. Changes nothing simulated.
    verbose: bool = False
    #: How the servo enters the solve. "pd_constraint": Drake's built-in PD, 12 constraints in
    #: every SAP solve. "spring_damper": the spring kp (q_d - q) + kd' v_d on the actuation
    #: input (clamped to the effort limit) and the damping as joint damping, which SAP steps
    #: implicitly; unsaturated the same step, with no PD constraints (docs/simulator.md).
    servo: str = experimental("pd_constraint")
    #: "discrete": the plant steps itself (SAP, ``time_step``). "cenic": a continuous plant
    #: under Drake's CENIC integrator at a fixed step of ``time_step`` (no error control).
    integration_scheme: str = experimental("discrete")
    #: Stiffness (N/m) of each foot sphere's point contact with the ground; null: SceneGraph's
    #: default, 1e6 N/m per geometry, so 5e5 N/m for the pair. The discrete plant (SAP) and
    #: CENIC both use it.
    point_contact_stiffness: float | None = experimental(None, gt=0)
    #: Hunt-Crossley dissipation (s/m) of that contact; null: SceneGraph's default, 50 s/m.
    #: CENIC uses it; SAP does not (it damps contact by its relaxation time, 0.1 s), so it
    #: leaves discrete episodes unchanged (docs/simulator.md, "Contact").
    hunt_crossley_dissipation: float | None = experimental(None, ge=0)


@dataclass
class DrakeSimConfig(SharedSimConfig, DrakeEngineConfig):
    """Settings of the Drake simulator; the defaults were chosen by measurement (docs/simulator.md).

    ``time_step`` 8 ms (SAP, ``near_rigid_threshold`` 0, symplectic servo, armature): the
    cheapest step per episode and the one every published Drake result used; on the gaits
    optimisers select, 4 ms gives a far better true value (docs/simulator.md, "Which step to
    optimise at"), which the Drake suite uses until the default follows. The servo
    gains are Drake's built-in PD. Dataclass fields follow the bases from right to left:
    Drake's keys, then the shared ones, the order of conf/sim/drake.yaml.

    ``final_time_step`` 1 ms: on optimised gaits the first step whose mean over held-out worlds
    is within the noise of 0.5 ms for the median gait, at 8x an 8 ms episode's cost
    (docs/simulator.md, "The true value"), so every run's true value is scored there.
    """

    #: Restated: the base :class:`gaitbench.api.SimulatorConfig` leaves it to each engine.
    plugin: str = "drake"
    final_time_step: float | None = 0.001


def check_sim_config(cfg: Any) -> None:
    """Reject settings that would make episodes meaningless, naming the key and what is allowed."""
    check_shared_sim_config(cfg)
    check_time_step(cfg)
    if not 0.0 <= float(cfg.near_rigid_threshold) <= 1.0:
        raise ValueError(
            f"sim.near_rigid_threshold must be in [0, 1], got {cfg.near_rigid_threshold}"
        )
    check_choices(
        cfg,
        {
            "contact_model": CONTACT_MODELS,
            "discrete_solver": DISCRETE_SOLVERS,
            "servo_discretization": SERVO_DISCRETIZATIONS,
            "servo": SERVOS,
            "integration_scheme": INTEGRATION_SCHEMES,
        },
    )
    if cfg.servo_discretization == "symplectic":
        check_symplectic_servo(cfg)


def check_symplectic_servo(cfg: Any) -> None:
    """The symplectic servo needs a non-negative stepped damping and a stable position term."""
    time_step, kp, kd = float(cfg.time_step), float(cfg.kp), float(cfg.kd)
    if kd < kp * time_step:
        raise ValueError(
            f"sim.kd must be >= sim.kp * sim.time_step = {kp * time_step:g} with "
            f"sim.servo_discretization=symplectic, got {kd}; lower sim.time_step or use "
            "sim.servo_discretization=backward_euler"
        )
    # Semi-implicit Euler on the servo spring is stable below 2 / omega; the joint's own
    # inertia only raises the bound, so armature alone gives a safe limit.
    stable_step = 2.0 * math.sqrt(float(cfg.armature) / kp)
    if not time_step < stable_step:
        raise ValueError(
            f"sim.time_step must be < 2 * sqrt(sim.armature / sim.kp) = {stable_step:g} s with "
            f"sim.servo_discretization=symplectic, got {time_step}; raise sim.armature or use "
            "sim.servo_discretization=backward_euler"
        )


def default_sim_config(**overrides: Any) -> Any:
    """Drake's defaults as a typed DictConfig, for scripts and tests without Hydra."""
    return structured_config(DrakeSimConfig, **overrides)


def world_keys(sim_cfg: Any) -> tuple[str, ...]:
    """The world keys Drake applies: all, but with ``sim.servo=spring_damper`` not the servo's
    (its spring gain is fixed in the diagram and its damping in the joints when built)."""
    if sim_cfg.servo == "spring_damper":
        return tuple(k for k in WORLD_KEYS if k not in ("kp_scale", "kd_scale", "effort_scale"))
    return WORLD_KEYS
