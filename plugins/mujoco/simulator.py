"""The MuJoCo episode runner: Drake's robot and servo law, the shared episode rules.

The model is generated from the robot's URDF (``gaitbench.robot``, its one description):
MuJoCo compiles it, and :func:`build_model` adds what a URDF cannot say (floating base,
ground, servos, contact softness). It is compiled once per process; an episode is ``mj_resetData``
plus a posture, so repeated episodes are bit-identical.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from typing import Any

import mujoco
import numpy as np
from gaitbench_plugins.mujoco.config import check_sim_config

from gaitbench.api import Engine, RobotState, stand_on_soles
from gaitbench.robot import FEET, LEG_JOINTS, TORSO, urdf
from gaitbench.trajectory import JointTrajectory

INTEGRATORS = {
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
}
CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}
#: The warnings MuJoCo counts when it resets a non-finite state: a failed episode.
BAD_NUMERICS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS)


def build_spec(sim_cfg: Any) -> mujoco.MjSpec:
    """The URDF as an MjSpec, with mass scale, floating torso, ground, servos and contact.

    MuJoCo's URDF import fuses the fixed arm and head links into the torso (``fusestatic``):
    identical motion, 11 % cheaper steps than 22 separate bodies.
    """
    text = ElementTree.tostring(urdf(float(sim_cfg.mass_scale)), encoding="unicode")
    spec = mujoco.MjSpec.from_string(text)
    spec.body(TORSO).add_freejoint()

    spec.option.timestep = float(sim_cfg.time_step)
    spec.option.integrator = INTEGRATORS[str(sim_cfg.integrator)]
    spec.option.cone = CONES[str(sim_cfg.cone)]
    solref = [float(sim_cfg.solref_timeconst), float(sim_cfg.solref_dampratio)]
    friction = float(sim_cfg.friction)
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1])
    # Equal values on both sides of every contact, so MuJoCo's mixing (max friction, mean
    # solref) yields exactly the configured values; condim 3 is sliding friction only, as in
    # Drake's point contact.
    for geom in spec.geoms:
        geom.friction = [friction, 0.0, 0.0]
        geom.condim = 3
        geom.solref = solref

    kp, kd, effort = float(sim_cfg.kp), float(sim_cfg.kd), float(sim_cfg.effort_limit)
    for name in LEG_JOINTS:
        spec.joint(name).armature = float(sim_cfg.armature)
        # force = kp * ctrl - kp * q - kd * v with ctrl = q_d + (kd / kp) v_d, clamped: Drake's
        # servo law kp (q_d - q) + kd (v_d - v) exactly.
        spec.add_actuator(
            name=name,
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            gainprm=[kp] + [0.0] * 9,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            biasprm=[0.0, -kp, -kd] + [0.0] * 7,
            forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            forcerange=[-effort, effort],
        )
    return spec


def build_model(sim_cfg: Any) -> mujoco.MjModel:
    """The compiled MuJoCo model for ``sim_cfg``."""
    return build_spec(sim_cfg).compile()


def hold(times: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """First-order hold of ``values`` (knots x joints) at times ``at``, held beyond the ends."""
    return np.stack([np.interp(at, times, values[:, j]) for j in range(values.shape[1])], axis=1)


class MujocoSimulator(Engine):
    """One compiled model per process; ``run_episode`` resets it and replays a trajectory."""

    name = "mujoco"
    errors = (mujoco.FatalError, ValueError)

    def __init__(self, sim_cfg: Any) -> None:
        check_sim_config(sim_cfg)
        super().__init__(sim_cfg)

    def build(self) -> None:
        """The compiled model, its data, and where the legs, torso and foot spheres are in it."""
        self.model = model = build_model(self.cfg)
        self.data = mujoco.MjData(model)
        self.torso = model.body(TORSO).id
        self.joint_qpos = np.array([model.jnt_qposadr[model.joint(n).id] for n in LEG_JOINTS])
        self.actuator_columns = np.array(
            [LEG_JOINTS.index(model.actuator(i).name) for i in range(model.nu)]
        )
        self.foot_geoms = [
            np.flatnonzero(
                (model.geom_bodyid == model.body(foot).id)
                & (model.geom_type == mujoco.mjtGeom.mjGEOM_SPHERE)
            )
            for foot in FEET
        ]
        self.foot_bodies = [model.body(foot).id for foot in FEET]
        (self.foot_sphere_radius,) = set(model.geom_size[np.concatenate(self.foot_geoms), 0])
        #: The compiled model's values a world changes, restored before every episode.
        self.nominal = {
            name: getattr(model, name).copy()
            for name in ("geom_friction", "body_mass", "body_inertia")
        }

    def _apply_world(self) -> tuple[float, float]:
        """``self.world`` written into the model's fields (from the compiled values, so the
        nominal world leaves them exactly as compiled); returns the servo gains (kp, kd)."""
        model, world, nominal, cfg = self.model, self.world, self.nominal, self.cfg
        model.geom_friction[:] = nominal["geom_friction"]
        if world.friction is not None:
            model.geom_friction[:, 0] = world.friction
        model.body_mass[:] = nominal["body_mass"] * world.mass_scale
        model.body_inertia[:] = nominal["body_inertia"] * world.mass_scale
        # A point mass at the torso's centre of mass: its central inertia is unchanged.
        model.body_mass[self.torso] += world.payload
        kp, kd = float(cfg.kp) * world.kp_scale, float(cfg.kd) * world.kd_scale
        effort = float(cfg.effort_limit) * world.effort_scale
        model.actuator_gainprm[:, 0] = kp
        model.actuator_biasprm[:, 1] = -kp
        model.actuator_biasprm[:, 2] = -kd
        model.actuator_forcerange[:] = [-effort, effort]
        model.opt.gravity[:] = world.gravity
        return kp, kd

    def load(self, trajectory: JointTrajectory, stops: np.ndarray) -> np.ndarray:
        """The world applied, then per-step actuator inputs q_d + (kd / kp) v_d up to the last
        stop, speeds clipped to the servo's."""
        dt = self.model.opt.timestep
        times = np.arange(round(stops[-1] / dt)) * dt
        limit = float(self.cfg.velocity_limit)
        q_desired = hold(trajectory.times, trajectory.positions, times)
        v_desired = np.clip(hold(trajectory.times, trajectory.velocities, times), -limit, limit)
        kp, kd = self._apply_world()
        controls = q_desired + kd / kp * v_desired
        self.controls = np.ascontiguousarray(controls[:, self.actuator_columns])
        return hold(trajectory.times, trajectory.positions, stops)

    def reset(self, leg_positions: np.ndarray) -> None:
        """Reset the data, then stand the robot on its soles over x = y = 0, as Drake does."""
        model, data = self.model, self.data
        mujoco.mj_resetData(model, data)
        self.step = 0
        data.qpos[self.joint_qpos] = leg_positions
        data.qpos[:7] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        mujoco.mj_kinematics(model, data)
        # With the torso at the world origin, world coordinates are torso coordinates.
        centres = [data.geom_xpos[geoms] for geoms in self.foot_geoms]
        flat = [data.xmat[foot].reshape(3, 3).T for foot in self.foot_bodies]
        heights = [[(centre @ R_WB.T)[:, 2].min() for centre in centres] for R_WB in flat]
        R_WB, base_height = stand_on_soles(flat, heights, self.foot_sphere_radius)
        quaternion = np.zeros(4)
        mujoco.mju_mat2Quat(quaternion, R_WB.flatten())
        data.qpos[:3] = [0.0, 0.0, base_height]
        data.qpos[3:7] = quaternion
        mujoco.mj_forward(model, data)

    def advance_to(self, t: float) -> None:
        """Step with each step's precomputed servo input; MuJoCo's time step divides the stops."""
        stop_step = round(t / self.model.opt.timestep)
        model, data, ctrl = self.model, self.data, self.data.ctrl
        for step in range(self.step, stop_step):
            ctrl[:] = self.controls[step]
            mujoco.mj_step(model, data)
        self.step = stop_step

    def state_is_finite(self) -> bool:
        """MuJoCo replaces a non-finite acceleration by a reset and counts a warning: not finite."""
        data = self.data
        if any(data.warning[w].number for w in BAD_NUMERICS):
            return False
        return bool(np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel)))

    def set_push(self, force: tuple[float, float] | None) -> None:
        """The torso's applied force (MuJoCo applies ``xfrc_applied`` at the centre of mass)."""
        self.data.xfrc_applied[self.torso, :3] = (0.0, 0.0, 0.0) if force is None else (*force, 0.0)

    def read_state(self) -> RobotState:
        data = self.data
        return RobotState(
            data.xpos[self.torso].copy(),
            data.xmat[self.torso].reshape(3, 3).copy(),
            data.qpos[self.joint_qpos],
        )
