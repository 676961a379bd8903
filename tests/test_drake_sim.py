"""The Drake simulator plugin: the robot model, real episodes, termination, and reset."""

import math

import numpy as np
import pytest
from gaitbench_plugins.drake import check_sim_config, default_sim_config
from gaitbench_plugins.drake.simulator import DrakeSimulator
from pydrake.geometry import Role

from gaitbench.plugins import build_registry, make_plugin_manager
from gaitbench.robot import JOINT_LOWER, JOINT_UPPER, LEG_JOINTS, WALK_READY
from gaitbench.trajectory import JointTrajectory

KNOT_SECONDS = 0.01
CYCLE_SECONDS = 0.96


def held_posture(seconds: float, deltas: dict[str, float] | None = None) -> JointTrajectory:
    """The walk-ready posture, with ``deltas`` (rad) added over the first second, then held."""
    times = np.arange(0.0, seconds + 1e-9, KNOT_SECONDS)
    positions = np.tile(WALK_READY, (times.size, 1))
    ramp = np.clip(times, 0.0, 1.0)
    for name, delta in (deltas or {}).items():
        positions[:, LEG_JOINTS.index(name)] += delta * ramp
    velocities = np.gradient(positions, times, axis=0)
    return JointTrajectory(times, positions, velocities, CYCLE_SECONDS)


@pytest.fixture(scope="module")
def simulator() -> DrakeSimulator:
    return DrakeSimulator(default_sim_config())


class TestConfig:
    def test_the_check_accepts_steps_up_to_20_ms(self):
        """The defaults pass; so does the largest step, 20 ms, which the symplectic servo still
        steps stably with the armature; a step beyond it is refused, naming the range."""
        assert check_sim_config(default_sim_config()) is None
        assert check_sim_config(default_sim_config(time_step=0.02)) is None
        with pytest.raises(ValueError, match=r"sim\.time_step must be in \(0, 0\.02\] s"):
            check_sim_config(default_sim_config(time_step=0.021))

    @pytest.mark.parametrize(
        "key,value,allowed",
        [
            ("time_step", -0.001, "> 0"),
            ("fall_height", 0.40, "below the standing torso height"),
            ("contact_model", "soft", "point, hydroelastic"),
            ("start_posture", "crouch", "first_knot, walk_ready"),
            ("near_rigid_threshold", 2.0, "[0, 1]"),
            ("armature", -0.001, ">= 0"),
            ("servo_discretization", "rk4", "symplectic, backward_euler"),
            ("servo", "pid", "pd_constraint, spring_damper"),
            ("integration_scheme", "rk4", "discrete, cenic"),
            ("final_time_step", 0.05, "null or in (0, 0.02]"),
        ],
    )
    def test_out_of_range_values_name_the_key_and_the_allowed_values(self, key, value, allowed):
        """An invalid value raises ValueError naming the key and what is allowed."""
        with pytest.raises(ValueError, match=rf"sim\.{key}.*") as error:
            check_sim_config(default_sim_config(**{key: value}))
        assert allowed in str(error.value)

    def test_the_symplectic_servo_refuses_a_negative_stepped_damping(self):
        """kd - kp * time_step < 0 cannot be stepped symplectically: the error says what to do."""
        with pytest.raises(ValueError, match=r"sim\.kd must be >= sim\.kp \* sim\.time_step"):
            check_sim_config(default_sim_config(kd=0.1))
        check_sim_config(default_sim_config(kd=0.1, servo_discretization="backward_euler"))

    def test_the_symplectic_servo_refuses_an_unstable_step(self):
        """Beyond 2 sqrt(armature / kp) the servo's explicit position term would blow up."""
        with pytest.raises(ValueError, match=r"sim\.time_step must be < 2 \* sqrt"):
            check_sim_config(default_sim_config(armature=0.0))

    def test_the_plugin_registers_the_simulator_and_its_schema(self):
        """Loading entry points provides sim=drake and the drake_schema config node."""
        registry = build_registry(make_plugin_manager())
        assert "drake" in registry.names("simulator")
        stored = []
        plugin = make_plugin_manager().get_plugin("drake")
        plugin.gaitbench_register_configs(register=lambda *args: stored.append(args))
        assert [(group, name) for group, name, _ in stored] == [("sim", "drake_schema")]


class TestModel:
    def test_model_has_20_servos_of_which_the_12_leg_joints_are_driven(self, simulator):
        """20 servo joints: 12 revolute leg joints with PD actuators, 8 fixed arm/head joints."""
        plant = simulator.plant
        joints = [plant.get_joint(i) for i in plant.GetJointIndices(simulator.model)]
        servos = [joint for joint in joints if joint.type_name() != "quaternion_floating"]
        assert len(servos) == 20
        driven = sorted(joint.name() for joint in servos if joint.num_velocities() == 1)
        assert driven == sorted(LEG_JOINTS)
        assert plant.num_actuated_dofs() == 12
        actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
        assert all(actuator.has_controller() for actuator in actuators)
        assert all(actuator.effort_limit() == pytest.approx(2.5) for actuator in actuators)

    def test_joint_limits_are_the_robots(self, simulator):
        """The plant's leg joint limits are gaitbench.robot's, which the gait model clips to."""
        np.testing.assert_array_equal(simulator.joint_lower, JOINT_LOWER)
        np.testing.assert_array_equal(simulator.joint_upper, JOINT_UPPER)

    def test_each_leg_joint_carries_the_servo_armature(self, simulator):
        """The reflected rotor inertia adds exactly ``armature`` to each leg joint's entry on the
        mass matrix diagonal."""
        plant, context = simulator.plant, simulator.plant.CreateDefaultContext()
        bare = DrakeSimulator(
            default_sim_config(armature=0.0, servo_discretization="backward_euler")
        )
        diagonal = plant.CalcMassMatrix(context).diagonal()
        bare_diagonal = bare.plant.CalcMassMatrix(bare.plant.CreateDefaultContext()).diagonal()
        for name in LEG_JOINTS:
            index = plant.GetJointByName(name).velocity_start()
            assert diagonal[index] - bare_diagonal[index] == pytest.approx(0.0033)

    @pytest.mark.parametrize(
        "discretization,damping", [("symplectic", 0.34), ("backward_euler", 0.5)]
    )
    def test_the_servo_gains_sap_gets(self, discretization, damping):
        """The symplectic servo hands SAP kd - kp * time_step (0.5 - 20 * 0.008 = 0.34)."""
        sim = DrakeSimulator(default_sim_config(servo_discretization=discretization))
        for index in sim.plant.GetJointActuatorIndices():
            gains = sim.plant.get_joint_actuator(index).get_controller_gains()
            assert (gains.p, gains.d) == pytest.approx((20.0, damping))

    def test_the_spring_damper_servo_leaves_sap_no_pd_constraint(self):
        """sim.servo=spring_damper: no actuator has PD gains (so SAP gets no PD constraint);
        each driven joint is damped by kd' + kp h = kd, the velocity term, stepped implicitly."""
        sim = DrakeSimulator(default_sim_config(servo="spring_damper"))
        for index in sim.plant.GetJointActuatorIndices():
            actuator = sim.plant.get_joint_actuator(index)
            assert not actuator.has_controller()
            assert actuator.joint().default_damping() == pytest.approx(0.5)

    def test_total_mass_is_scaled_to_2_9_kg(self, simulator):
        """All masses scaled by 2.9/3.11: the robot weighs 2.9 kg."""
        plant, context = simulator.plant, simulator.plant_context
        assert plant.CalcTotalMass(context) == pytest.approx(2.9, abs=0.005)

    def test_robot_is_0_455_m_tall_with_straight_legs(self, simulator):
        """Sole to head top with every joint at zero is the published 0.455 m."""
        plant = simulator.plant
        context = plant.CreateDefaultContext()
        inspector = simulator.scene_graph.model_inspector()
        head = plant.GetBodyByName("head")
        (visual,) = inspector.GetGeometries(
            plant.GetBodyFrameIdOrThrow(head.index()), Role.kIllustration
        )
        X_WG = plant.EvalBodyPoseInWorld(context, head).multiply(inspector.GetPoseInFrame(visual))
        head_top = X_WG.translation()[2] + inspector.GetShape(visual).height() / 2
        sole = (
            min(
                (plant.EvalBodyPoseInWorld(context, foot).multiply(centers.T))[2].min()
                for foot, centers in zip(
                    simulator.foot_bodies, simulator.foot_sphere_centers, strict=True
                )
            )
            - simulator.foot_sphere_radius
        )
        assert head_top - sole == pytest.approx(0.455, abs=0.002)

    @pytest.mark.parametrize(
        "joint,angle,axis,sign",
        [
            ("l_hip_pitch", -0.5, 0, +1),  # flexion (negative) swings the foot forward
            ("l_knee", 0.5, 0, -1),  # flexion (positive) swings the foot back
            ("l_hip_roll", 0.3, 1, +1),  # rotation about +x lifts the left foot leftward
            ("r_hip_roll", 0.3, 1, +1),  # same axis direction on the right leg
        ],
    )
    def test_joint_angles_follow_the_shared_convention(self, simulator, joint, angle, axis, sign):
        """A positive angle rotates about the joint's +x/+y/+z world axis on both legs."""
        plant = simulator.plant
        context = plant.CreateDefaultContext()
        foot = plant.GetBodyByName(f"{joint[0]}_foot")
        before = plant.EvalBodyPoseInWorld(context, foot).translation()
        plant.GetJointByName(joint).set_angle(context, angle)
        after = plant.EvalBodyPoseInWorld(context, foot).translation()
        assert sign * (after[axis] - before[axis]) > 0.02


class TestEpisodes:
    def test_robot_stands_for_15_s_in_the_ready_posture(self, simulator):
        """A constant walk-ready trajectory stands the whole episode (timeout), not drifting."""
        episode = simulator.run_episode(held_posture(15.0))
        assert episode.termination == "timeout"
        assert episode.sim_seconds == pytest.approx(15.0)
        assert episode.fall_time is None
        assert abs(episode.distance) < 0.01 and abs(episode.lateral_drift) < 0.005
        assert episode.base_path[:, 3].min() > 0.30
        assert episode.tracking_rms < 0.02
        expected_times = [*np.arange(16) * CYCLE_SECONDS, 15.0]
        np.testing.assert_allclose(episode.interval_times, expected_times)
        assert episode.interval_xy.shape == (17, 2)
        np.testing.assert_allclose(episode.interval_xy[0], [0.0, 0.0], atol=1e-12)

    def test_a_bad_gait_falls(self, simulator):
        """Bending both hips forward by 0.9 rad topples the robot: termination 'fell'."""
        episode = simulator.run_episode(
            held_posture(5.0, {"l_hip_pitch": -0.9, "r_hip_pitch": -0.9})
        )
        assert episode.termination == "fell" and episode.fell
        assert 0.0 < episode.fall_time < 2.0
        assert episode.sim_seconds == pytest.approx(episode.fall_time)
        assert episode.interval_times[-1] == pytest.approx(episode.fall_time)

    def test_leaning_forward_reaches_a_short_goal(self):
        """Leaning forward moves the torso 3 cm: a 2 cm goal ends the episode with 'goal'."""
        simulator = DrakeSimulator(default_sim_config(goal_distance=0.02, max_seconds=5.0))
        episode = simulator.run_episode(
            held_posture(5.0, {"l_ankle_pitch": -0.08, "r_ankle_pitch": -0.08})
        )
        assert episode.termination == "goal"
        assert 0.0 < episode.goal_time <= episode.sim_seconds < 5.0
        assert episode.base_path[-1, 1] >= 0.02

    def test_nan_target_gives_a_failed_episode_with_a_reason(self, simulator):
        """A NaN in the targets is reported as a failed episode, never raised."""
        trajectory = held_posture(2.0)
        trajectory.positions[50, 3] = math.nan
        episode = simulator.run_episode(trajectory)
        assert episode.termination == "failed"
        assert "NaN" in episode.failure

    def test_joints_are_mapped_by_name(self, simulator):
        """A trajectory listing its joints in another order drives the same joints."""
        simulator_short = DrakeSimulator(default_sim_config(max_seconds=2.0))
        standard = held_posture(2.0, {"l_hip_roll": 0.1, "r_knee": 0.2})
        order = np.random.default_rng(0).permutation(len(LEG_JOINTS))
        shuffled = JointTrajectory(
            standard.times,
            standard.positions[:, order],
            standard.velocities[:, order],
            CYCLE_SECONDS,
            joints=tuple(LEG_JOINTS[i] for i in order),
        )
        expected = simulator_short.run_episode(standard)
        np.testing.assert_array_equal(
            simulator_short.run_episode(shuffled).base_path, expected.base_path
        )

    @pytest.mark.parametrize(
        "overrides", [{}, {"servo": "spring_damper"}, {"integration_scheme": "cenic"}]
    )
    def test_context_reset_repeats_an_episode_bit_for_bit(self, overrides):
        """The same trajectory gives identical results before and after another episode (CENIC
        too, whose reused Hessian would otherwise carry over from the episode before)."""
        simulator = DrakeSimulator(default_sim_config(max_seconds=3.0, **overrides))
        lean = held_posture(3.0, {"l_ankle_roll": 0.05, "r_hip_pitch": -0.1})
        first = simulator.run_episode(lean)
        simulator.run_episode(held_posture(3.0, {"l_hip_pitch": -0.9, "r_hip_pitch": -0.9}))
        again = simulator.run_episode(lean)
        np.testing.assert_array_equal(again.base_path, first.base_path)
        np.testing.assert_array_equal(again.interval_xy, first.interval_xy)
        assert again.tracking_rms == first.tracking_rms

    def test_the_symplectic_servo_walks_the_same_distance_at_any_step(self):
        """Stepped symplectically, the reference walk's distance does not depend on the time
        step (docs/simulator.md): 8 ms and 2 ms agree within 0.5 % over four gait cycles."""
        from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

        gait = make_gait_model(default_gait_config())
        trajectory = gait.trajectory(gait.reference(), 3.84)
        distances = [
            DrakeSimulator(default_sim_config(time_step=step, max_seconds=3.84))
            .run_episode(trajectory)
            .distance
            for step in (0.008, 0.002)
        ]
        assert distances[0] > 0.3
        assert distances[0] == pytest.approx(distances[1], rel=0.005)

    @pytest.mark.parametrize(
        "overrides", [{"servo": "spring_damper"}, {"integration_scheme": "cenic"}]
    )
    def test_the_other_servo_and_integrator_walk_as_the_default(self, overrides):
        """The spring-damper servo (unsaturated the same step) and CENIC at a fixed 8 ms step
        walk the reference gait within 5 % of the default over four cycles (spring-damper:
        0.15 % measured, CENIC 3 %: its compliant contact differs)."""
        from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

        gait = make_gait_model(default_gait_config())
        trajectory = gait.trajectory(gait.reference(), 3.84)
        default, other = (
            DrakeSimulator(default_sim_config(max_seconds=3.84, **extra)).run_episode(trajectory)
            for extra in ({}, overrides)
        )
        assert default.distance > 0.3 and other.termination == "timeout"
        assert other.distance == pytest.approx(default.distance, rel=0.05)

    def test_the_reference_walk_reaches_the_goal(self, simulator):
        """The gait model's reference chromosome walks 1.70 m inside 15 s without falling."""
        from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

        gait = make_gait_model(default_gait_config())
        episode = simulator.run_episode(gait.trajectory(gait.reference(), 15.0))
        assert episode.termination == "goal"
        assert episode.goal_time < 15.0
        assert episode.distance >= 1.70


class TestContactParameters:
    """``point_contact_stiffness`` and ``hunt_crossley_dissipation`` on the foot contact."""

    @staticmethod
    def walk(**overrides):
        """Two seconds of the reference walk (the start ramp and the first steps)."""
        from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

        gait = make_gait_model(default_gait_config())
        cfg = default_sim_config(max_seconds=2.0, **overrides)
        return DrakeSimulator(cfg).run_episode(gait.trajectory(gait.reference(), 2.0))

    @pytest.mark.parametrize("scheme", ["discrete", "cenic"])
    def test_null_is_todays_contact_and_a_changed_stiffness_is_not(self, scheme):
        """Null keys are bit-identical to keys not given and to SceneGraph's defaults written
        out (5e5 N/m for the pair, 50 s/m); a softer contact walks differently."""
        today = self.walk(integration_scheme=scheme)
        for contact in (
            {"point_contact_stiffness": None, "hunt_crossley_dissipation": None},
            {"point_contact_stiffness": 5e5, "hunt_crossley_dissipation": 50.0},
        ):
            same = self.walk(integration_scheme=scheme, **contact)
            np.testing.assert_array_equal(same.base_path, today.base_path)
        softer = self.walk(integration_scheme=scheme, point_contact_stiffness=3e4)
        assert softer.distance != today.distance
        assert not np.array_equal(softer.base_path, today.base_path)

    def test_the_dissipation_acts_on_cenic_only(self):
        """Hunt-Crossley dissipation is CENIC's contact damping; SAP ignores it (it damps by
        its relaxation time), so a discrete episode does not change."""
        for scheme, changes in (("discrete", False), ("cenic", True)):
            today = self.walk(integration_scheme=scheme)
            other = self.walk(integration_scheme=scheme, hunt_crossley_dissipation=5.0)
            assert (not np.array_equal(other.base_path, today.base_path)) is changes
