"""The MuJoCo simulator plugin: the same robot and episode record as Drake, and crosscheck."""

import dataclasses
import json

import numpy as np
import pytest
from gaitbench_plugins.drake import default_sim_config as default_drake_config
from gaitbench_plugins.drake.simulator import DrakeSimulator
from gaitbench_plugins.mujoco import check_sim_config, default_sim_config
from gaitbench_plugins.mujoco.simulator import MujocoSimulator
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model
from mlflow.tracking import MlflowClient

from gaitbench.config import compose
from gaitbench.plugins import registry
from gaitbench.results import schema
from gaitbench.robot import LEG_JOINTS, WALK_READY
from gaitbench.trajectory import JointTrajectory

EPISODE_SECONDS = 3.0


@pytest.fixture(scope="module")
def mujoco_sim() -> MujocoSimulator:
    return MujocoSimulator(default_sim_config(max_seconds=EPISODE_SECONDS))


@pytest.fixture(scope="module")
def drake_sim() -> DrakeSimulator:
    return DrakeSimulator(default_drake_config(max_seconds=EPISODE_SECONDS))


@pytest.fixture(scope="module")
def reference_walk() -> JointTrajectory:
    gait = make_gait_model(default_gait_config())
    return gait.trajectory(gait.reference(), EPISODE_SECONDS)


def held_posture(seconds: float) -> JointTrajectory:
    times = np.arange(0.0, seconds + 1e-9, 0.01)
    positions = np.tile(WALK_READY, (times.size, 1))
    return JointTrajectory(times, positions, np.zeros_like(positions), 0.96)


def drake_masses(drake_sim: DrakeSimulator) -> dict[str, float]:
    plant = drake_sim.plant
    return {
        plant.get_body(i).name(): plant.get_body(i).default_mass()
        for i in plant.GetBodyIndices(drake_sim.model)
    }


class TestConfig:
    def test_sim_mujoco_composes_registers_and_passes_its_check(self):
        """``sim=mujoco`` composes from conf/sim/mujoco.yaml and the registry knows it."""
        cfg = compose(["sim=mujoco"])
        assert cfg.sim.plugin == "mujoco" and cfg.sim.solref_timeconst == 0.005
        check_sim_config(cfg.sim)
        assert "mujoco" in registry().names("simulator")

    def test_shared_keys_have_drake_defaults(self):
        """Keys both schemas have (except the time steps: an engine's own, and the final
        re-evaluation's, measured for Drake only) default to the same values."""
        drake, mujoco = default_drake_config(), default_sim_config()
        for key in set(drake) & set(mujoco) - {"plugin", "time_step", "final_time_step"}:
            assert drake[key] == mujoco[key], key

    @pytest.mark.parametrize(
        "key,value,allowed",
        [
            ("time_step", -0.001, "> 0"),
            ("solref_timeconst", 0.001, ">= 2 * sim.time_step"),
            ("cone", "round", "pyramidal, elliptic"),
            ("start_posture", "crouch", "first_knot, walk_ready"),
            ("armature", 0.0, "<= 0.001 s with sim.armature=0"),
        ],
    )
    def test_bad_values_name_the_key_and_the_allowed_values(self, key, value, allowed):
        with pytest.raises(ValueError, match=rf"sim\.{key}") as error:
            check_sim_config(default_sim_config(**{key: value}))
        assert allowed in str(error.value)


class TestSameModel:
    def test_joints_and_limits_equal_drakes(self, mujoco_sim, drake_sim):
        """The driven joints are Drake's 12 revolute joints, with the same limits."""
        model = mujoco_sim.model
        hinges = [model.joint(i).name for i in range(model.njnt) if model.jnt_type[i] == 3]
        assert hinges == list(LEG_JOINTS)
        assert [model.actuator(i).name for i in range(model.nu)] == list(LEG_JOINTS)
        ranges = np.array([model.joint(name).range for name in LEG_JOINTS])
        np.testing.assert_allclose(ranges[:, 0], drake_sim.joint_lower)
        np.testing.assert_allclose(ranges[:, 1], drake_sim.joint_upper)

    def test_every_leg_joint_has_the_servo_armature(self, mujoco_sim):
        """The reflected rotor inertia, as in Drake, on each of the 12 leg joints only."""
        model = mujoco_sim.model
        for name in LEG_JOINTS:
            assert model.dof_armature[model.joint(name).dofadr[0]] == pytest.approx(0.0033)
        assert model.dof_armature.sum() == pytest.approx(12 * 0.0033)

    def test_masses_and_inertias_equal_drakes(self, mujoco_sim, drake_sim):
        """Every moving link's mass and principal inertia match; the fixed links are in the
        torso; the totals agree within 1e-6 kg."""
        model, masses = mujoco_sim.model, drake_masses(drake_sim)
        mujoco_masses = {model.body(i).name: model.body_mass[i] for i in range(1, model.nbody)}
        fused = set(masses) - set(mujoco_masses)
        assert fused == {"neck", "head"} | {
            f"{s}_{link}" for s in "lr" for link in ("shoulder", "upper_arm", "lower_arm")
        }
        for name, mass in mujoco_masses.items():
            expected = masses[name] + (sum(masses[f] for f in fused) if name == "torso" else 0)
            assert mass == pytest.approx(expected, rel=1e-12), name
        assert sum(mujoco_masses.values()) == pytest.approx(sum(masses.values()), abs=1e-6)
        for name in mujoco_masses.keys() - {"torso"}:
            inertia = drake_sim.plant.GetBodyByName(name).default_spatial_inertia()
            principal = inertia.Shift(inertia.get_com()).CalcRotationalInertia()
            np.testing.assert_allclose(
                np.sort(model.body(name).inertia),
                np.sort(principal.CalcPrincipalMomentsOfInertia()),
                rtol=1e-9,
            )


class TestEpisodes:
    def test_an_episode_in_each_engine_gives_the_same_record(
        self, mujoco_sim, drake_sim, reference_walk
    ):
        """Same Episode type and fields, same stop times and gait-cycle samples."""
        episodes = [sim.run_episode(reference_walk) for sim in (drake_sim, mujoco_sim)]
        drake_episode, mujoco_episode = episodes
        assert [type(e) for e in episodes] == [type(drake_episode)] * 2
        assert dataclasses.asdict(drake_episode).keys() == dataclasses.asdict(mujoco_episode).keys()
        assert drake_episode.extra.keys() == mujoco_episode.extra.keys()
        np.testing.assert_allclose(drake_episode.base_path[:, 0], mujoco_episode.base_path[:, 0])
        np.testing.assert_allclose(drake_episode.interval_times, mujoco_episode.interval_times)
        np.testing.assert_allclose(drake_episode.base_path[0, 1:], mujoco_episode.base_path[0, 1:])

    def test_reference_gait_walks_forward_as_far_as_in_drake(
        self, mujoco_sim, drake_sim, reference_walk
    ):
        """The reference walk moves forward in MuJoCo, within 5 % of Drake's distance."""
        mujoco_episode = mujoco_sim.run_episode(reference_walk)
        drake_episode = drake_sim.run_episode(reference_walk)
        assert mujoco_episode.termination == "timeout"
        assert mujoco_episode.distance > 0.2
        assert mujoco_episode.distance == pytest.approx(drake_episode.distance, rel=0.05)

    def test_standing_5_s_does_not_fall(self):
        """The ready posture held for 5 s stands still on its soles."""
        simulator = MujocoSimulator(default_sim_config(max_seconds=5.0))
        episode = simulator.run_episode(held_posture(5.0))
        assert episode.termination == "timeout" and episode.sim_seconds == pytest.approx(5.0)
        assert abs(episode.distance) < 0.01 and abs(episode.lateral_drift) < 0.005
        assert episode.base_path[:, 3].min() > 0.30

    def test_repeated_episodes_are_identical(self, mujoco_sim, reference_walk):
        """Reset restores everything: a second episode repeats the first bit for bit."""
        first, second = (mujoco_sim.run_episode(reference_walk) for _ in range(2))
        np.testing.assert_array_equal(first.base_path, second.base_path)

    def test_bad_trajectory_gives_a_failed_episode(self, mujoco_sim):
        """NaN targets fail the episode with a reason instead of raising."""
        trajectory = held_posture(1.0)
        trajectory.positions[5, 2] = np.nan
        episode = mujoco_sim.run_episode(trajectory)
        assert episode.termination == "failed" and "NaN" in episode.failure


@pytest.mark.slow
class TestCrosscheck:
    def test_crosscheck_logs_the_transfer_gap_to_the_run(self, cli, tmp_path, store):
        """A real run, then ``crosscheck <run id> sim=mujoco`` logs metrics and a JSON."""
        run = cli(
            [
                "optimizer.pop_size=4",
                "optimizer.generations=1",
                "sim.max_seconds=1.0",
                "evaluator=serial",
                f"tracker.tracking_uri={store}",
                f"output_dir={tmp_path}/out",
            ],
            cwd=tmp_path,
        )
        assert run.returncode == 0, run.stderr
        client = MlflowClient(store)
        (tracked,) = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
        run_id = tracked.info.run_id

        checked = cli(["crosscheck", run_id, "sim=mujoco", "--tracking-uri", store], cwd=tmp_path)
        assert checked.returncode == 0, checked.stderr
        metrics = client.get_run(run_id).data.metrics
        for sim in ("drake", "mujoco"):
            for name in ("fitness", "distance", "fell"):
                assert f"crosscheck_{sim}_{name}" in metrics
        assert metrics["crosscheck_drake_fitness"] == pytest.approx(metrics[schema.FINAL_BEST])
        assert metrics["crosscheck_fitness_gap"] == pytest.approx(
            metrics["crosscheck_mujoco_fitness"] - metrics["crosscheck_drake_fitness"]
        )
        folder = client.download_artifacts(run_id, "crosscheck/mujoco.json", str(tmp_path))
        result = json.loads(open(folder).read())
        assert result["sim_configs"]["mujoco"]["max_seconds"] == 1.0

        unknown = cli(["crosscheck", "0" * 32, "--tracking-uri", store], cwd=tmp_path)
        assert unknown.returncode == 2
        assert unknown.stderr.strip().count("\n") == 0 and "Traceback" not in unknown.stderr
