"""The engine-independent episode rules: the per-stop supervisor, stop times, shared checks."""

import math
import subprocess
import sys

import numpy as np
import pytest
from omegaconf import OmegaConf

from gaitbench import robot
from gaitbench.simulation import (
    SharedSimConfig,
    Supervisor,
    check_shared_sim_config,
    stand_on_soles,
    stop_times,
    trajectory_problem,
)
from gaitbench.trajectory import LEG_JOINTS, JointTrajectory

CYCLE = 0.96
START = np.array([0.0, 0.0, 0.3])
NO_ERROR = np.zeros(len(LEG_JOINTS))
UPRIGHT = 1.0


def walk(supervisor: Supervisor, times, speed=0.1, z=0.3, cos_tilt=UPRIGHT) -> int:
    """Feed a straight walk at ``speed`` (m/s); returns how many stops were observed."""
    for count, t in enumerate(times, start=1):
        if supervisor.observe(t, np.array([speed * t, 0.01 * t, z]), cos_tilt, NO_ERROR):
            return count
    return len(times)


class TestSupervisor:
    def test_fall_by_height(self):
        supervisor = Supervisor(SharedSimConfig(), CYCLE, START)
        assert not supervisor.observe(0.25, np.array([0.0, 0.0, 0.25]), UPRIGHT, NO_ERROR)
        assert supervisor.observe(0.48, np.array([0.0, 0.0, 0.19]), UPRIGHT, NO_ERROR)
        episode = supervisor.episode(0.0)
        assert episode.termination == "fell" and episode.fall_time == 0.48
        assert episode.sim_seconds == 0.48 and episode.goal_time is None
        assert episode.extra["min_torso_height"] == 0.19

    def test_fall_by_tilt(self):
        supervisor = Supervisor(SharedSimConfig(fall_tilt_deg=45.0), CYCLE, START)
        assert not supervisor.observe(0.25, START, math.cos(math.radians(44.0)), NO_ERROR)
        assert supervisor.observe(0.5, START, math.cos(math.radians(46.0)), NO_ERROR)
        episode = supervisor.episode(0.0)
        assert episode.termination == "fell" and episode.fall_time == 0.5
        assert episode.extra["max_torso_tilt_deg"] == pytest.approx(46.0)

    def test_goal_time_is_interpolated_between_the_last_two_stops(self):
        supervisor = Supervisor(SharedSimConfig(goal_distance=0.3), CYCLE, START)
        assert not supervisor.observe(1.0, np.array([0.2, 0.0, 0.3]), UPRIGHT, NO_ERROR)
        assert supervisor.observe(2.0, np.array([0.4, 0.0, 0.3]), UPRIGHT, NO_ERROR)
        episode = supervisor.episode(0.0)
        assert episode.termination == "goal" and episode.fall_time is None
        assert episode.goal_time == pytest.approx(1.5)
        assert episode.sim_seconds == 2.0

    def test_goal_counts_from_the_start_position(self):
        start = np.array([0.5, 0.0, 0.3])
        supervisor = Supervisor(SharedSimConfig(goal_distance=0.3), CYCLE, start)
        assert not supervisor.observe(1.0, np.array([0.75, 0.0, 0.3]), UPRIGHT, NO_ERROR)
        assert supervisor.observe(2.0, np.array([0.85, 0.0, 0.3]), UPRIGHT, NO_ERROR)
        assert supervisor.episode(0.0).goal_time == pytest.approx(1.5)

    def test_timeout(self):
        cfg = SharedSimConfig(max_seconds=3.0)
        supervisor = Supervisor(cfg, CYCLE, START)
        stops = stop_times(cfg.max_seconds, cfg.path_rate, CYCLE)
        assert walk(supervisor, stops) == stops.size
        episode = supervisor.episode(0.25)
        assert episode.termination == "timeout" and episode.sim_seconds == 3.0
        assert episode.fall_time is None and episode.goal_time is None
        assert episode.wall_seconds == 0.25
        np.testing.assert_array_equal(episode.base_path[:, 0], np.concatenate([[0.0], stops]))
        np.testing.assert_array_equal(episode.base_path[0, 1:], START)

    def test_samples_at_every_cycle_boundary(self):
        cfg = SharedSimConfig(max_seconds=2 * CYCLE)
        supervisor = Supervisor(cfg, CYCLE, START)
        walk(supervisor, stop_times(cfg.max_seconds, cfg.path_rate, CYCLE))
        episode = supervisor.episode(0.0)
        np.testing.assert_allclose(episode.interval_times, [0.0, CYCLE, 2 * CYCLE])
        np.testing.assert_allclose(episode.interval_xy[:, 0], 0.1 * episode.interval_times)
        assert episode.interval_xy.shape == (3, 2)

    def test_a_partial_last_interval_is_appended(self):
        cfg = SharedSimConfig(max_seconds=2.5)
        supervisor = Supervisor(cfg, CYCLE, START)
        walk(supervisor, stop_times(cfg.max_seconds, cfg.path_rate, CYCLE))
        episode = supervisor.episode(0.0)
        np.testing.assert_allclose(episode.interval_times, [0.0, CYCLE, 2 * CYCLE, 2.5])
        np.testing.assert_allclose(episode.interval_xy[-1], [0.25, 0.025])
        episode.cycle_seconds = CYCLE
        assert episode.complete_intervals() == 2

    def test_tracking_rms_over_joints_and_stops(self):
        supervisor = Supervisor(SharedSimConfig(), CYCLE, START)
        supervisor.observe(0.25, START, UPRIGHT, np.full(len(LEG_JOINTS), 0.1))
        supervisor.observe(0.5, START, UPRIGHT, np.full(len(LEG_JOINTS), 0.2))
        assert supervisor.episode(0.0).tracking_rms == pytest.approx(math.sqrt(0.025))


class TestStopTimes:
    def test_half_cycles_path_samples_and_the_end(self):
        stops = stop_times(1.0, 4.0, CYCLE)
        np.testing.assert_allclose(stops, [0.25, 0.48, 0.5, 0.75, 0.96, 1.0])

    def test_no_stop_after_the_end(self):
        assert stop_times(15.0, 4.0, CYCLE)[-1] == 15.0


def checked(**overrides) -> None:
    """Run the shared check on a typed config, as the engines' checks do."""
    check_shared_sim_config(OmegaConf.structured(SharedSimConfig(**overrides)))


class TestChecks:
    def test_the_defaults_are_the_robots_figures(self):
        """The servo and mass defaults are gaitbench.robot's: MX-28 at 12 V, 2.9 kg."""
        defaults = SharedSimConfig()
        assert (defaults.kp, defaults.kd) == (20.0, 0.5)
        assert (defaults.effort_limit, defaults.velocity_limit) == (2.5, 5.76)
        assert defaults.armature == robot.SERVO_ARMATURE == 0.0033
        assert defaults.mass_scale * robot.URDF_MASS == pytest.approx(2.9)

    def test_fall_height_must_stay_below_the_standing_torso(self):
        """The check accepts the defaults and a fall height just under the straight-leg torso
        height, and refuses that height itself."""
        assert checked() is None
        assert checked(fall_height=robot.STANDING_TORSO_HEIGHT - 1e-6) is None
        with pytest.raises(ValueError, match=r"sim\.fall_height must be in \(0, 0\.3417\)"):
            checked(fall_height=robot.STANDING_TORSO_HEIGHT)

    @pytest.mark.parametrize(
        "key,value",
        [("kp", 0.0), ("kd", -1.0), ("fall_height", 0.35), ("fall_tilt_deg", 91.0)],
    )
    def test_bad_values_name_the_key(self, key, value):
        with pytest.raises(ValueError, match=rf"sim\.{key}"):
            checked(**{key: value})

    def test_bad_start_posture_names_the_choices(self):
        with pytest.raises(ValueError, match="first_knot, walk_ready"):
            checked(start_posture="crouch")

    def test_trajectory_problems(self):
        times = np.array([0.0, 1.0])
        positions = np.zeros((2, len(LEG_JOINTS)))
        good = JointTrajectory(times, positions, positions, CYCLE)
        assert trajectory_problem(good) is None
        backwards = JointTrajectory(times[::-1].copy(), positions, positions, CYCLE)
        assert "strictly increasing" in trajectory_problem(backwards)
        nan = JointTrajectory(times, positions + np.nan, positions, CYCLE)
        assert "positions contain NaN" in trajectory_problem(nan)


class TestStandOnSoles:
    FLAT_LEFT, FLAT_RIGHT = "left flat", "right flat"

    def test_the_foot_that_is_lower_when_flat_stands(self):
        """Flat on the left foot the right one would be lower: the right foot stands, and the
        torso rises until its lowest sphere (centre -0.32) touches the ground."""
        orientations = [self.FLAT_LEFT, self.FLAT_RIGHT]
        heights = [[-0.30, -0.31], [-0.29, -0.32]]
        assert stand_on_soles(orientations, heights, 0.005) == (self.FLAT_RIGHT, 0.325)

    def test_with_both_feet_level_the_first_stands(self):
        """In the ready posture both soles are level: the left foot's orientation is taken."""
        orientations = [self.FLAT_LEFT, self.FLAT_RIGHT]
        heights = [[-0.317, -0.317], [-0.317, -0.317]]
        assert stand_on_soles(orientations, heights, 0.005) == (self.FLAT_LEFT, 0.322)


def test_the_core_imports_no_engine_and_no_plugin():
    """MuJoCo workers must not pay for pydrake: the robot and the shared episode import neither
    engine, no plugin and no tracker."""
    code = (
        "import sys, gaitbench.robot, gaitbench.simulation; "
        "print(sorted({m.split('.')[0] for m in sys.modules} & "
        "{'pydrake', 'mujoco', 'gaitbench_plugins', 'mlflow'}))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.strip() == "[]", result.stderr
