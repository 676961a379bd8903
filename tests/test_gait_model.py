"""The poly_tfs gait model: genes, the paper's equations, mirroring, continuity, the reference."""

import json

import numpy as np
import pytest
from gaitbench_plugins.poly_tfs import default_gait_config, engine, make_gait_model
from gaitbench_plugins.poly_tfs.model import MIRROR

from gaitbench.genome import FRONTAL, SAGITTAL
from gaitbench.robot import JOINT_LOWER, JOINT_UPPER, LEG_JOINTS, WALK_READY

T = 0.48
#: Fit error bounds (rad RMS at the samples): polynomial joints, sagittal Fourier, roll.
FIT_BOUNDS = {
    "support.hip_pitch": 0.005,
    "support.knee": 0.006,
    "support.ankle_pitch": 0.005,
    "swing.hip_pitch": 0.006,
    "swing.knee": 0.010,
    "swing.ankle_pitch": 0.006,
    "support.hip_roll": 0.001,
    "swing.hip_roll": 0.001,
    "support.ankle_roll": 0.001,
    "swing.ankle_roll": 0.001,
}


@pytest.fixture(scope="module")
def model():
    return make_gait_model(default_gait_config())


def layout_only(**overrides):
    """A model of another layout without fitting its reference (a zero chromosome stands in)."""
    from gaitbench_plugins.poly_tfs.equations import gene_count
    from gaitbench_plugins.poly_tfs.model import PolyTfsModel

    cfg = default_gait_config(**overrides)
    return PolyTfsModel(cfg, reference=np.zeros(gene_count(cfg)))


def no_ramp_no_blend(**overrides):
    return make_gait_model(default_gait_config(ramp_seconds=0.0, blend_seconds=0.0, **overrides))


class TestGenes:
    def test_default_layout_has_the_papers_87_genes(self, model):
        """15 polynomial coefficients, then 8 equations x 3 terms x (A, B, C)."""
        layout = model.layout
        assert layout.size == 87
        assert layout.kinds.count("poly") == 15
        assert sum(layout.kinds.count(k) for k in "ABC") == 72
        assert layout.names[:5] == tuple(f"support.hip_pitch.a{k}" for k in range(5))
        assert layout.names[15:18] == (
            "swing.hip_pitch.A1",
            "swing.hip_pitch.B1",
            "swing.hip_pitch.C1",
        )
        assert {
            "support.knee.a3",
            "swing.knee.A2",
            "swing.knee.B2",
            "swing.knee.C2",
            "both.hip_yaw.A1",
            "support.hip_roll.C3",
            "swing.ankle_roll.B2",
        } <= set(layout.names)

    def test_planes_split_pitch_genes_from_roll_and_yaw(self, model):
        """Sagittal: the six pitch equations (42 genes); frontal: yaw and the four rolls."""
        layout = model.layout
        sagittal = [n for n, p in zip(layout.names, layout.planes, strict=True) if p == SAGITTAL]
        assert len(sagittal) == 15 + 27
        assert all(n.split(".")[1] in ("hip_pitch", "knee", "ankle_pitch") for n in sagittal)
        assert layout.plane_mask(FRONTAL).sum() == 45

    @pytest.mark.parametrize(
        "overrides,size",
        [
            ({"poly_degree": 5}, 18 + 72),
            ({"tfs_terms": 2}, 15 + 48),
            ({"share_yaw": False}, 15 + 81),
            ({"share_frontal": True}, 15 + 54),
        ],
    )
    def test_gene_count_follows_degree_terms_and_sharing(self, overrides, size):
        """Every structural option changes the gene count as the equations say."""
        layout = layout_only(**overrides).layout
        assert layout.size == size
        assert len(set(layout.names)) == size

    def test_conditioned_bounds_are_absolute_per_gene_type(self, model):
        """poly +-0.10, A +-0.10 rad, C +-0.30 rad around the reference; B inside its band."""
        layout, reference = model.layout, model.reference()
        kinds = np.array(layout.kinds)
        half = (layout.upper - layout.lower) / 2
        np.testing.assert_allclose(half[kinds == "poly"], 0.10)
        np.testing.assert_allclose(half[kinds == "A"], 0.10)
        np.testing.assert_allclose(half[kinds == "C"], 0.30)
        assert np.all((reference >= layout.lower) & (reference <= layout.upper))

    def test_non_finite_genes_are_rejected(self, model):
        """A NaN gene raises ValueError naming the gene."""
        x = model.reference()
        x[3] = np.nan
        with pytest.raises(ValueError, match="support.hip_pitch.a3"):
            model.trajectory(x, 1.0)


class TestEquations:
    def test_polynomial_is_eq1_in_centred_time(self):
        """Conditioned: theta = sum a_k u^k with u = (t - T/2) / (T/2)."""
        m = layout_only()
        x = np.zeros(m.layout.size)
        x[m.layout.names.index("support.knee.a0")] = 0.5
        x[m.layout.names.index("support.knee.a2")] = 0.2
        x[m.layout.names.index("support.knee.a4")] = -0.1
        q, dq = m.step_angles(x, np.array([0.0, 0.36]))
        knee = 3
        assert q[0, knee] == pytest.approx(0.5 + 0.2 - 0.1)
        assert q[1, knee] == pytest.approx(0.5 + 0.2 * 0.25 - 0.1 * 0.0625)
        assert dq[1, knee] == pytest.approx((0.4 * 0.5 - 0.4 * 0.125) / 0.24)

    def test_polynomial_is_eq1_in_seconds_when_literal(self):
        """Literal: theta = sum a_k t^k in raw seconds."""
        m = layout_only(parameterisation="literal")
        x = np.zeros(m.layout.size)
        x[m.layout.names.index("support.hip_pitch.a1")] = 2.0
        x[m.layout.names.index("support.hip_pitch.a3")] = -3.0
        q, _ = m.step_angles(x, np.array([0.3]))
        assert q[0, 2] == pytest.approx(2.0 * 0.3 - 3.0 * 0.027)

    def test_fourier_series_is_eq2(self):
        """theta = sum A_i sin(B_i t + C_i); conditioned t is measured from the step centre."""
        for parameterisation, t0 in (("literal", 0.0), ("conditioned", T / 2)):
            m = layout_only(parameterisation=parameterisation)
            x = np.zeros(m.layout.size)
            genes = {"A1": 0.3, "B1": 1.0, "C1": 0.2, "A2": 0.1, "B2": 7.0, "C2": -1.0}
            for gene, value in genes.items():
                x[m.layout.names.index(f"swing.knee.{gene}")] = value
            q, _ = m.step_angles(x, np.array([0.1]))
            t = 0.1 - t0
            expected = 0.3 * np.sin(1.0 * t + 0.2) + 0.1 * np.sin(7.0 * t - 1.0)
            assert q[0, 9] == pytest.approx(expected)

    def test_shared_yaw_drives_both_legs(self):
        """The single hip-yaw equation gives the same angle to support and swing leg."""
        m = layout_only()
        x = np.zeros(m.layout.size)
        x[m.layout.names.index("both.hip_yaw.A2")] = 0.05
        x[m.layout.names.index("both.hip_yaw.B2")] = 8.0
        q, _ = m.step_angles(x, np.linspace(0, T, 7))
        np.testing.assert_allclose(q[:, 0], q[:, 6])
        assert np.abs(q[:, 0]).max() > 0.01


class TestTrajectory:
    def test_legs_swap_roles_mirrored_after_each_step(self, model):
        """Left at t + 0.48 equals right at t, with roll and yaw signs flipped."""
        m = no_ramp_no_blend()
        traj = m.trajectory(m.reference(), 2.0)
        i = np.arange(5, 40)
        shift = int(round(T / m.cfg.knot_seconds))
        np.testing.assert_allclose(traj.positions[i + shift, :6], MIRROR * traj.positions[i, 6:])
        np.testing.assert_allclose(traj.positions[i + shift, 6:], MIRROR * traj.positions[i, :6])

    def test_targets_are_continuous_at_step_boundaries(self):
        """For random chromosomes in bounds, no position jumps and rates match the positions."""
        dt = 0.0005
        m = make_gait_model(default_gait_config(knot_seconds=dt))
        rng = np.random.default_rng(1)
        for x in rng.uniform(m.layout.lower, m.layout.upper, size=(5, m.layout.size)):
            traj = m.trajectory(x, 2.0)
            q, dq = traj.positions, traj.velocities
            moved = np.abs(np.diff(q, axis=0))
            assert np.all(moved <= np.maximum(np.abs(dq[:-1]), np.abs(dq[1:])) * dt * 1.5 + 2e-4)
            np.testing.assert_allclose(np.diff(q, axis=0) / dt, (dq[:-1] + dq[1:]) / 2, atol=0.05)

    def test_unblended_boundaries_jump(self, model):
        """Without the blend a random chromosome jumps at a boundary: the blend is doing work."""
        m = make_gait_model(default_gait_config(blend_seconds=0.0, ramp_seconds=0.0))
        x = m.initial_population(1, np.random.default_rng(2))[0]
        x += np.random.default_rng(3).uniform(-1, 1, x.size) * (m.layout.upper - m.layout.lower) / 2
        x = np.clip(x, m.layout.lower, m.layout.upper)
        traj = m.trajectory(x, 1.0)
        k = int(round(T / m.cfg.knot_seconds))
        assert np.abs(traj.positions[k] - traj.positions[k - 1]).max() > 0.02

    def test_targets_are_clipped_to_joint_limits(self):
        """A chromosome driving the knee far past its limits yields targets inside them."""
        m = layout_only()
        x = np.zeros(m.layout.size)
        x[m.layout.names.index("support.knee.a0")] = -5.0
        x[m.layout.names.index("swing.hip_pitch.A1")] = 3.0
        traj = m.trajectory(x, 1.0)
        assert np.all(traj.positions >= JOINT_LOWER - 1e-12)
        assert np.all(traj.positions <= JOINT_UPPER + 1e-12)
        assert np.any(traj.positions == JOINT_LOWER)

    def test_trajectory_has_knots_and_cycle_length(self, model):
        """Knots every 10 ms up to the episode's end; a cycle is two steps."""
        traj = model.trajectory(model.reference(), 2.0)
        assert traj.cycle_seconds == pytest.approx(2 * T)
        assert traj.joints == LEG_JOINTS
        assert traj.times[1] == pytest.approx(0.01) and traj.times[-1] == pytest.approx(2.0)

    def test_the_optional_ramp_starts_at_walk_ready(self):
        """With ramp_seconds > 0 the first knot is the walk-ready posture, the gait after it."""
        m = make_gait_model(default_gait_config(ramp_seconds=0.96))
        plain = make_gait_model(default_gait_config())
        traj = m.trajectory(m.reference(), 2.0)
        np.testing.assert_allclose(traj.positions[0], WALK_READY)
        np.testing.assert_allclose(
            traj.positions[-1], plain.trajectory(m.reference(), 2.0).positions[-1]
        )


class TestPopulation:
    def test_around_reference_is_seeded_clipped_and_starts_with_the_reference(self, model):
        """Same seed, same population; inside bounds; row 0 is the reference."""
        a = model.initial_population(10, np.random.default_rng(7))
        b = model.initial_population(10, np.random.default_rng(7))
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a[0], model.reference())
        assert np.all((a >= model.layout.lower) & (a <= model.layout.upper))
        assert not np.allclose(a[1], model.reference())

    def test_uniform_covers_the_bounds(self):
        """init.kind=uniform draws over the whole box."""
        m = make_gait_model(default_gait_config(init={"kind": "uniform"}))
        pop = m.initial_population(200, np.random.default_rng(0))
        width = m.layout.upper - m.layout.lower
        assert np.all((pop >= m.layout.lower) & (pop <= m.layout.upper))
        assert np.all(np.ptp(pop, axis=0) > 0.8 * width)

    def test_unknown_init_kind_is_rejected(self):
        """A misspelt init.kind names the allowed ones."""
        m = make_gait_model(default_gait_config(init={"kind": "sobol"}))
        with pytest.raises(ValueError, match="around_reference, uniform"):
            m.initial_population(3, np.random.default_rng(0))


class TestReference:
    def test_reference_is_stored_by_gene_name(self, model):
        """reference.json holds the default chromosome with its gene names."""
        from gaitbench_plugins.poly_tfs.model import REFERENCE_PATH

        entry = json.loads(REFERENCE_PATH.read_text())["chromosomes"][model.key]
        assert tuple(entry["names"]) == model.layout.names
        np.testing.assert_allclose(entry["values"], model.reference())

    @pytest.mark.parametrize("parameterisation", ["conditioned", "literal"])
    def test_fit_error_is_below_the_stated_bounds(self, parameterisation):
        """The fit matches the engine within a few mrad, also between the samples."""
        from gaitbench_plugins.poly_tfs.fit import dense_rms

        m = make_gait_model(default_gait_config(parameterisation=parameterisation))
        rms = dense_rms(m, m.reference(), engine.EngineParams())
        for joint, bound in FIT_BOUNDS.items():
            assert rms[joint] < bound, joint

    def test_model_replays_the_engine_step(self, model):
        """Without ramp or blend, the targets follow the engine's commanded angles."""
        m = no_ramp_no_blend()
        t = np.arange(2.0, 4.0, 0.01)
        traj = m.trajectory(m.reference(), 4.0)
        q = np.array([traj.at(ti) for ti in t])
        truth = engine.joint_angles(t)
        assert np.sqrt(np.mean((q - truth) ** 2)) < 0.01


class TestPlugin:
    def test_hooks_register_the_model_and_its_schema(self):
        """The plugin registers gait model ``poly_tfs`` and config ``gait/poly_tfs_schema``."""
        import gaitbench_plugins.poly_tfs as plugin

        models, configs = [], []
        plugin.gaitbench_register_gait_models(register=lambda *a: models.append(a))
        plugin.gaitbench_register_configs(register=lambda *a: configs.append(a))
        assert models == [("poly_tfs", plugin.make_gait_model)]
        assert configs == [("gait", "poly_tfs_schema", plugin.PolyTfsConfig)]

    def test_unknown_parameterisation_is_rejected(self):
        """A misspelt parameterisation names the allowed ones."""
        with pytest.raises(ValueError, match="conditioned"):
            make_gait_model(default_gait_config(parameterisation="raw"))

    def test_plot_step_writes_a_figure(self, model, tmp_path):
        """The tracker can log a Fig. 2-like PNG of any chromosome."""
        path = model.plot_step(model.reference(), tmp_path / "step.png")
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
class TestWalks:
    def test_reference_walks_forward_in_drake(self, model):
        """A 3-s Drake episode of the reference: no fall, forward progress, little drift."""
        from gaitbench_plugins.drake import default_sim_config
        from gaitbench_plugins.drake.simulator import DrakeSimulator

        simulator = DrakeSimulator(default_sim_config(max_seconds=3.0))
        episode = simulator.run_episode(model.trajectory(model.reference(), 3.0))
        assert episode.termination == "timeout"
        assert episode.distance > 0.2
        assert abs(episode.lateral_drift) < 0.1
