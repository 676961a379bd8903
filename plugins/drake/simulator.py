"""The Drake episode runner: a Darwin-OP-class humanoid replaying joint trajectories open-loop.

The diagram (plant, scene graph, trajectory source) is built once per process; each episode
swaps the trajectory into the source and resets a Context, which is far cheaper than a
rebuild (docs/simulator.md has the measured costs). A replay logs the robot's state at
``frame_rate`` and may pass a Meshcat, which the diagram then also publishes to; optimisation
never does either.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from typing import Any

import numpy as np
from gaitbench_plugins.drake.config import check_sim_config
from pydrake.geometry import (
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    HalfSpace,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Role,
    RoleAssign,
    Sphere,
)
from pydrake.math import BsplineBasis, RigidTransform
from pydrake.multibody.contact_solvers import IcfSolverParameters
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    ExternallyAppliedSpatialForce,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PdControllerGains, SpatialInertia
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    LogVectorOutput,
    MatrixGain,
    Saturation,
    TrajectorySource,
)
from pydrake.trajectories import BsplineTrajectory

from gaitbench.api import Engine, RobotState, stand_on_soles
from gaitbench.robot import DRAKE_NAMESPACE, FEET, LEG_JOINTS, TORSO, WALK_READY, urdf
from gaitbench.trajectory import JointTrajectory
from gaitbench.world import World


def model_text(mass_scale: float, friction: float) -> str:
    """The robot's URDF with every mass and inertia scaled and the foot friction set.

    Friction is written into the feet so that Drake's combination rule (2 µ1 µ2 / (µ1 + µ2))
    with an equal ground value gives exactly ``friction``.
    """
    robot = urdf(mass_scale)
    for tag in ("mu_dynamic", "mu_static"):
        for element in robot.iter(f"{{{DRAKE_NAMESPACE}}}{tag}"):
            element.set("value", repr(float(friction)))
    return ElementTree.tostring(robot, encoding="unicode")


class DrakeSimulator(Engine):
    """One diagram per process; ``run_episode`` resets it and replays a trajectory."""

    name = "drake"
    #: Drake reports solver failures and bad numerics as RuntimeError or ValueError.
    errors = (RuntimeError, ValueError)

    def __init__(
        self,
        sim_cfg: Any,
        meshcat: Any = None,
        frame_rate: float = 30.0,
        log_states: bool = False,
    ) -> None:
        """``meshcat`` (a pydrake Meshcat, for replays only) adds a visualizer and a state log;
        ``log_states`` the state log alone (the replay's pictures need no Meshcat server).

        Both only publish (no state of their own), so episodes stay bit-identical to the plain
        diagram's; without either the diagram is exactly the optimisation one.
        """
        check_sim_config(sim_cfg)
        #: How far ahead (s) the servo targets are read: one step for the symplectic servo.
        self.target_lead = (
            float(sim_cfg.time_step) if sim_cfg.servo_discretization == "symplectic" else 0.0
        )
        self.meshcat = meshcat
        self.log_states = log_states or meshcat is not None
        self.frame_rate = float(frame_rate)
        self.visualizer = None
        self.state_log = None
        super().__init__(sim_cfg)

    # --- construction ---------------------------------------------------------------

    def build(self) -> None:
        """Plant, scene graph and trajectory source, with the servo gains and limits set."""
        cfg = self.cfg
        builder = DiagramBuilder()
        cenic = cfg.integration_scheme == "cenic"
        plant_config = MultibodyPlantConfig(
            # CENIC integrates a continuous plant; the discrete plant steps itself.
            time_step=0.0 if cenic else float(cfg.time_step),
            discrete_contact_approximation=str(cfg.discrete_solver),
            contact_model="point" if cfg.contact_model == "point" else "hydroelastic_with_fallback",
            sap_near_rigid_threshold=float(cfg.near_rigid_threshold),
            use_sampled_output_ports=False,
        )
        plant, scene_graph = AddMultibodyPlant(plant_config, builder)
        (self.model,) = Parser(plant).AddModelsFromString(
            model_text(float(cfg.mass_scale), float(cfg.friction)), "urdf"
        )
        self._register_ground(plant)
        self._set_foot_contact(plant, scene_graph)
        # Without a model-instance argument: before Finalize() the per-instance overload can
        # return an empty list, which would silently leave every servo without gains.
        self.actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
        self.plant = plant
        self._set_servos(self.world)
        for actuator in self.actuators:
            if cfg.servo == "spring_damper":
                # SAP steps joint damping implicitly, as it does the PD's velocity term.
                kp, kd = self.servo_gains
                actuator.joint().set_default_damping(kd + kp * float(cfg.time_step))
            # armature is already the reflected inertia, so the gear ratio stays 1.
            actuator.set_default_rotor_inertia(float(cfg.armature))
            actuator.set_default_gear_ratio(1.0)
        plant.Finalize()

        self.torso = plant.GetBodyByName(TORSO, self.model)
        actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(self.model)]
        actuator_joint_names = [actuator.joint().name() for actuator in actuators]
        #: Column of LEG_JOINTS feeding each actuator, in actuator order (the desired-state order).
        self.actuator_columns = np.array([LEG_JOINTS.index(name) for name in actuator_joint_names])
        self.joint_position_indices = np.array(
            [plant.GetJointByName(name, self.model).position_start() for name in LEG_JOINTS]
        )
        self.joint_lower = np.array(
            [plant.GetJointByName(n, self.model).position_lower_limits()[0] for n in LEG_JOINTS]
        )
        self.joint_upper = np.array(
            [plant.GetJointByName(n, self.model).position_upper_limits()[0] for n in LEG_JOINTS]
        )

        ready = WALK_READY
        self.trajectory_source = builder.AddSystem(
            TrajectorySource(
                self._desired_state_trajectory(
                    np.array([0.0, 1.0]), np.vstack([ready, ready]), np.zeros((2, len(LEG_JOINTS)))
                )
            )
        )
        if cfg.servo == "pd_constraint":
            builder.Connect(
                self.trajectory_source.get_output_port(),
                plant.get_desired_state_input_port(self.model),
            )
        else:
            self._add_spring_servo(builder, plant)
        if self.log_states:
            self._add_replay_outputs(builder, plant, scene_graph)
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        if cenic:
            self._use_cenic()
        self.context = self.simulator.get_mutable_context()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.default_context = self.context.Clone()
        self.scene_graph = scene_graph
        self._collect_foot_spheres(scene_graph)
        self.bodies = [plant.get_body(i) for i in plant.GetBodyIndices(self.model)]
        self.body_masses = [body.default_mass() for body in self.bodies]
        self.torso_com = self.torso.CalcCenterOfMassInBodyFrame(self.plant_context)
        inspector = scene_graph.model_inspector()
        self.proximity = [
            (geometry, inspector.GetProximityProperties(geometry))
            for geometry in inspector.GetAllGeometryIds(Role.kProximity)
        ]
        self.push_port_fixed = False

    def _set_servos(self, world: World) -> None:
        """Gains, torque limit and gravity of ``world``, on the plant (not the Context: Drake's
        Python binds no Context setter for them); the plant reads them at every step.

        The stepped PD damps kp * time_step more than the continuous law; the symplectic servo
        takes it off again (docs/simulator.md, "Servos").
        """
        cfg = self.cfg
        kp, kd = float(cfg.kp) * world.kp_scale, float(cfg.kd) * world.kd_scale
        if cfg.servo_discretization == "symplectic":
            kd -= kp * float(cfg.time_step)
        #: The stepped servo's gains (N·m/rad, N·m·s/rad), as SAP's PD constraint gets them
        #: (``servo=spring_damper`` builds them into the diagram: no world scales them).
        self.servo_gains = (kp, kd)
        gains = PdControllerGains(p=kp, d=kd)
        for actuator in self.actuators:
            if cfg.servo == "pd_constraint":
                actuator.set_controller_gains(gains)
            actuator.set_effort_limit(float(cfg.effort_limit) * world.effort_scale)
        self.plant.mutable_gravity_field().set_gravity_vector(np.array(world.gravity))
        self.servo_world = (world.kp_scale, world.kd_scale, world.effort_scale, world.gravity)

    def _apply_world(self, world: World) -> None:
        """``world`` on the freshly reset Context (masses, friction) and on the plant (servos,
        gravity, where they differ from the last episode's); the nominal world sets nothing."""
        if (world.kp_scale, world.kd_scale, world.effort_scale, world.gravity) != self.servo_world:
            self._set_servos(world)
        context = self.plant_context
        if world.mass_scale != 1.0 or world.payload:
            for body, mass in zip(self.bodies, self.body_masses, strict=True):
                body.SetMass(context, mass * world.mass_scale)
        if world.payload:
            # A point mass at the torso's centre of mass: its central inertia is unchanged.
            M = self.torso.CalcSpatialInertiaInBodyFrame(context)
            central = M.Shift(self.torso_com).CalcRotationalInertia()
            self.torso.SetSpatialInertiaInBodyFrame(
                context,
                SpatialInertia.MakeFromCentralInertia(
                    M.get_mass() + world.payload, self.torso_com, central
                ),
            )
        if world.friction is not None:
            friction = CoulombFriction(world.friction, world.friction)
            scene_context = self.scene_graph.GetMyMutableContextFromRoot(self.context)
            source = self.plant.get_source_id()
            for geometry, properties in self.proximity:
                changed = ProximityProperties(properties)
                changed.UpdateProperty("material", "coulomb_friction", friction)
                self.scene_graph.AssignRole(
                    scene_context, source, geometry, changed, RoleAssign.kReplace
                )
        if self.push_port_fixed or world.pushes:
            self.set_push(None)

    def set_push(self, force: tuple[float, float] | None) -> None:
        """The torso's applied force, fixed on the plant's input port (none: an empty list)."""
        forces = []
        if force is not None:
            push = ExternallyAppliedSpatialForce()
            push.body_index = self.torso.index()
            push.p_BoBq_B = self.torso_com
            push.F_Bq_W = SpatialForce(np.zeros(3), np.array([force[0], force[1], 0.0]))
            forces.append(push)
        self.plant.get_applied_spatial_force_input_port().FixValue(self.plant_context, forces)
        self.push_port_fixed = True

    def _use_cenic(self) -> None:
        """CENIC at a fixed step of ``time_step``, with the solver tolerances the faithful-step
        criterion was measured with (docs/simulator.md).

        ``pydrake.multibody.cenic`` registers the integrator's Python type, so that the
        simulator hands back a CenicIntegrator with ``SetSolverParameters``.
        """
        import pydrake.multibody.cenic  # noqa: F401

        ApplySimulatorConfig(
            SimulatorConfig(
                integration_scheme="cenic",
                max_step_size=float(self.cfg.time_step),
                use_error_control=False,
            ),
            self.simulator,
        )
        parameters = IcfSolverParameters()
        parameters.min_tolerance = 1e-6
        parameters.enable_hessian_reuse = True
        self.simulator.get_mutable_integrator().SetSolverParameters(parameters)

    def _add_spring_servo(self, builder: DiagramBuilder, plant: Any) -> None:
        """The servo as an explicit spring on the actuation input and implicit joint damping.

        u = clamp(kp (q_d - q) + kd' v_d, ±effort_limit), with kd' and the target lead of the
        PD constraint, and joint damping kd' + kp h: unsaturated, the same step as SAP's PD
        constraint (docs/simulator.md, "Servos"), without its 12 constraints in the SAP solve.
        The clamp leaves the damping out, so it is approximate.
        """
        kp, kd = self.servo_gains
        joints = len(self.actuator_columns)
        identity = np.eye(joints)
        target_gain = builder.AddSystem(MatrixGain(np.hstack([kp * identity, kd * identity])))
        # The plant's [q; v] -> -kp q of the driven joints, in actuator order.
        driven = [
            plant.get_joint_actuator(i).joint().index()
            for i in plant.GetJointActuatorIndices(self.model)
        ]
        selection = -kp * plant.MakeStateSelectorMatrix(driven)[:joints]
        state_gain = builder.AddSystem(MatrixGain(selection))
        adder = builder.AddSystem(Adder(2, joints))
        limit = float(self.cfg.effort_limit)
        clamp = builder.AddSystem(Saturation(np.full(joints, -limit), np.full(joints, limit)))
        builder.Connect(self.trajectory_source.get_output_port(), target_gain.get_input_port())
        builder.Connect(plant.get_state_output_port(), state_gain.get_input_port())
        builder.Connect(target_gain.get_output_port(), adder.get_input_port(0))
        builder.Connect(state_gain.get_output_port(), adder.get_input_port(1))
        builder.Connect(adder.get_output_port(), clamp.get_input_port())
        builder.Connect(clamp.get_output_port(), plant.get_actuation_input_port(self.model))

    def _add_replay_outputs(self, builder: DiagramBuilder, plant: Any, scene_graph: Any) -> None:
        """A log of [q; v] of the robot and, given a Meshcat, its visualizer, at ``frame_rate``."""
        period = 1.0 / self.frame_rate
        if self.meshcat is not None:
            self.visualizer = MeshcatVisualizer.AddToBuilder(
                builder, scene_graph, self.meshcat, MeshcatVisualizerParams(publish_period=period)
            )
        self.state_log = LogVectorOutput(plant.get_state_output_port(self.model), builder, period)

    def logged_states(self) -> tuple[np.ndarray, np.ndarray]:
        """Times and robot positions q (one row per frame) of the last episode (replays only)."""
        log = self.state_log.FindLog(self.context)
        return log.sample_times().copy(), log.data()[: self.plant.num_positions(self.model)].T

    def _register_ground(self, plant: Any) -> None:
        """A half-space at z = 0 with the configured friction (rigid if hydroelastic)."""
        friction = float(self.cfg.friction)
        properties = ProximityProperties()
        AddContactMaterial(friction=CoulombFriction(friction, friction), properties=properties)
        if self.cfg.contact_model == "hydroelastic":
            AddRigidHydroelasticProperties(properties=properties)
        plant.RegisterCollisionGeometry(
            plant.world_body(), RigidTransform(), HalfSpace(), "ground", self._contact(properties)
        )

    def _contact(self, properties: ProximityProperties) -> ProximityProperties:
        """A copy of ``properties`` with the configured point-contact stiffness and dissipation.

        Drake combines a pair's stiffnesses in series (k1 k2 / (k1 + k2)) and its dissipations
        weighted by the other's stiffness, so writing twice the stiffness, and the dissipation
        as it is, into both the feet and the ground gives the pair exactly the configured
        values. A null key writes nothing: SceneGraph's default (1e6 N/m per geometry, 50 s/m)
        stays.
        """
        changed = ProximityProperties(properties)
        for key, factor in (("point_contact_stiffness", 2.0), ("hunt_crossley_dissipation", 1.0)):
            if self.cfg.get(key) is not None:
                changed.UpdateProperty("material", key, factor * float(self.cfg[key]))
        return changed

    def _set_foot_contact(self, plant: Any, scene_graph: Any) -> None:
        """The foot spheres' proximity properties, with the configured contact (``_contact``)."""
        if self.cfg.point_contact_stiffness is None and self.cfg.hunt_crossley_dissipation is None:
            return
        inspector = scene_graph.model_inspector()
        for name in FEET:
            foot = plant.GetBodyByName(name, self.model)
            for geometry in plant.GetCollisionGeometriesForBody(foot):
                properties = self._contact(inspector.GetProximityProperties(geometry))
                scene_graph.AssignRole(
                    plant.get_source_id(), geometry, properties, RoleAssign.kReplace
                )

    def _collect_foot_spheres(self, scene_graph: Any) -> None:
        """Sphere centres in each foot frame and their radius, to rest the soles on the ground."""
        inspector = scene_graph.model_inspector()
        self.foot_bodies = [self.plant.GetBodyByName(name, self.model) for name in FEET]
        self.foot_sphere_centers = []
        radii = set()
        for foot in self.foot_bodies:
            centers = []
            for geometry_id in self.plant.GetCollisionGeometriesForBody(foot):
                shape = inspector.GetShape(geometry_id)
                if isinstance(shape, Sphere):
                    centers.append(inspector.GetPoseInFrame(geometry_id).translation())
                    radii.add(shape.radius())
            self.foot_sphere_centers.append(np.array(centers))
        (self.foot_sphere_radius,) = radii

    def _desired_state_trajectory(
        self, times: np.ndarray, positions: np.ndarray, velocities: np.ndarray
    ) -> BsplineTrajectory:
        """First-order hold on [q_d; v_d] in actuator order, speeds clipped to the servo's,
        ``target_lead`` ahead (the source's value at t is the target at t + lead).

        An order-2 B-spline with the knots doubled at the ends is exactly that hold, and
        builds about 9x faster than PiecewisePolynomial.FirstOrderHold (docs/performance.md).
        """
        limit = float(self.cfg.velocity_limit)
        q_desired = positions[:, self.actuator_columns]
        v_desired = np.clip(velocities[:, self.actuator_columns], -limit, limit)
        knots = times - self.target_lead
        values = np.hstack([q_desired, v_desired])
        return BsplineTrajectory(
            BsplineBasis(2, np.concatenate([knots[:1], knots, knots[-1:]])),
            [row[:, np.newaxis] for row in values],
        )

    # --- episode --------------------------------------------------------------------

    def set_trajectory(self, trajectory: JointTrajectory) -> BsplineTrajectory:
        """Swap the trajectory (LEG_JOINTS order) into the source, no rebuild; returns the
        desired-state spline."""
        desired = self._desired_state_trajectory(
            trajectory.times, trajectory.positions, trajectory.velocities
        )
        self.trajectory_source.UpdateTrajectory(desired)
        return desired

    def load(self, trajectory: JointTrajectory, stops: np.ndarray) -> np.ndarray:
        desired = self.set_trajectory(trajectory)
        # The source's value at t - lead is the target at t, in actuator order.
        q_desired = [desired.value(stop - self.target_lead)[: len(LEG_JOINTS), 0] for stop in stops]
        return np.array(q_desired)[:, np.argsort(self.actuator_columns)]

    def reset(self, leg_positions: np.ndarray) -> None:
        """Restore the initial Context, then stand the robot on its soles over x = y = 0."""
        self.context.SetTimeStateAndParametersFrom(self.default_context)
        self._apply_world(self.world)
        if self.state_log is not None:
            self.state_log.FindMutableLog(self.context).Clear()
        q = self.plant.GetPositions(self.plant_context)
        q[self.joint_position_indices] = leg_positions
        self.plant.SetPositions(self.plant_context, q)
        self.plant.SetFreeBodyPose(self.plant_context, self.torso, RigidTransform())
        # With the torso at the world origin, poses in world are poses in the torso frame B.
        X_BF = [
            self.plant.EvalBodyPoseInWorld(self.plant_context, foot) for foot in self.foot_bodies
        ]
        p_BS_feet = [
            X.multiply(centers.T) for X, centers in zip(X_BF, self.foot_sphere_centers, strict=True)
        ]
        flat = [X.rotation().inverse() for X in X_BF]
        heights = [[R_WB.multiply(p_BS)[2].min() for p_BS in p_BS_feet] for R_WB in flat]
        R_WB, base_height = stand_on_soles(flat, heights, self.foot_sphere_radius)
        self.plant.SetFreeBodyPose(
            self.plant_context, self.torso, RigidTransform(R_WB, [0.0, 0.0, base_height])
        )
        if self.cfg.integration_scheme == "cenic":
            # CENIC keeps its Hessian for reuse across Initialize(): a fresh integrator keeps
            # an episode from depending on the one before (1e-7 m apart after 3 s).
            self._use_cenic()
        self.simulator.Initialize()

    def advance_to(self, t: float) -> None:
        self.simulator.AdvanceTo(t)

    def state_is_finite(self) -> bool:
        return bool(np.all(np.isfinite(self.plant.GetPositionsAndVelocities(self.plant_context))))

    def read_state(self) -> RobotState:
        X_WB = self.torso.EvalPoseInWorld(self.plant_context)
        joints = self.plant.GetPositions(self.plant_context)[self.joint_position_indices]
        return RobotState(X_WB.translation(), X_WB.rotation().matrix(), joints)


def drake_simulator(sim_cfg: Any, meshcat: Any = None, log_states: bool = False) -> DrakeSimulator:
    """Drake's log at ``sim.verbose``'s level, then the diagram (:class:`DrakeSimulator`)."""
    import logging

    # pydrake routes Drake's log through this Python logger and follows its level.
    logging.getLogger("drake").setLevel(
        logging.INFO if sim_cfg.get("verbose", False) else logging.ERROR
    )
    return DrakeSimulator(sim_cfg, meshcat=meshcat, log_states=log_states)
