"""Both engines on the shared base (gaitbench.simulation.Engine) and their plugins' hooks.

Both reproduce the episodes they simulated before the shared base:
``fixtures/engine_episodes.json`` holds the records of the reference gait and perturbed copies
(walking, falling, reaching the goal) and the engine versions that made them: the lock's
(``constraints.txt``: drake 1.51.1 on Python 3.11, mujoco 4.0.1) and drake 1.58.0, the lock's on
Python 3.12+. Under a recorded version every field is equal bit for bit; under another (a newer
release) the endings must be equal and every number within :data:`TOLERANCE`, and the test
warns which versions differ. Regenerate the fixture only for an
intended change of the physics or of the locked engines: ``python tests/test_engines.py``; add
the episodes of another installed engine version (Python 3.12's drake) with
``python tests/test_engines.py --add-installed-versions``.
"""

import json
import math
import platform
import warnings
from pathlib import Path

import numpy as np
import pytest
from gaitbench_plugins.drake import default_sim_config as drake_config
from gaitbench_plugins.drake.simulator import DrakeSimulator
from gaitbench_plugins.mujoco import default_sim_config as mujoco_config
from gaitbench_plugins.mujoco.simulator import MujocoSimulator
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model
from omegaconf import OmegaConf

from gaitbench import versions
from gaitbench.config import compose
from gaitbench.plugins import make_plugin_manager
from gaitbench.robot import LEG_JOINTS, WALK_READY

FIXTURE = Path(__file__).parent / "fixtures" / "engine_episodes.json"
#: Engine settings of each recorded case: the defaults (15 s), and 6-s episodes from the other
#: start posture (and, in Drake, with the other servo discretisation).
SHORT = {"start_posture": "walk_ready", "max_seconds": 6.0}
CASES = {
    "drake": (DrakeSimulator, drake_config, {}),
    "drake_walk_ready_backward_euler": (
        DrakeSimulator,
        drake_config,
        {**SHORT, "servo_discretization": "backward_euler"},
    ),
    "mujoco": (MujocoSimulator, mujoco_config, {}),
    "mujoco_walk_ready": (MujocoSimulator, mujoco_config, SHORT),
}
#: Under an engine version the fixture has no record of: the same ending (termination, episode
#: length and sample times, which fall on control steps) and each number within these absolute
#: tolerances (s, m, rad, deg; the goal time is interpolated between steps). What a robot does
#: while it falls is chaotic, so of a fall only its ending and its time are compared. Measured
#: on the walks: MuJoCo 4.1 and 4.2 against 4.0.1 differ by at most 1.4e-6 m and 3.4e-4 deg;
#: Drake 1.58 against 1.51.1 by 3.2e-4 m forward, 5.5e-3 m sideways (a 6-s walk), 7e-5 rad of
#: tracking and 1e-5 deg, and its one late fall ends at the same step 8 cm further on. A change
#: beyond 1 cm or 1 deg is another gait, not another release's rounding.
TOLERANCE = {
    "fall_time": 1e-3,
    "goal_time": 1e-3,
    "distance": 1e-2,
    "lateral_drift": 1e-2,
    "interval_xy": 1e-2,
    "tracking_rms": 1e-3,
    "min_torso_height": 1e-2,
    "max_torso_tilt_deg": 1.0,
}
EXACT = ("termination", "sim_seconds", "interval_times")
OF_A_FALL = ("fall_time",)


def record(episode) -> dict:
    """The fields of an Episode that the fitness and the reports read, JSON-ready."""
    return {
        "termination": episode.termination,
        "sim_seconds": float(episode.sim_seconds),
        "fall_time": None if episode.fall_time is None else float(episode.fall_time),
        "goal_time": None if episode.goal_time is None else float(episode.goal_time),
        "distance": episode.distance,
        "lateral_drift": episode.lateral_drift,
        "tracking_rms": episode.tracking_rms,
        "extra": {key: float(value) for key, value in episode.extra.items()},
        "interval_times": episode.interval_times.tolist(),
        "interval_xy": episode.interval_xy.tolist(),
    }


def simulate(case: str, chromosomes: list[list[float]]) -> list[dict]:
    """The records of ``chromosomes`` in one case's engine."""
    engine, config, overrides = CASES[case]
    simulator = engine(config(**overrides))
    gait = make_gait_model(default_gait_config())
    seconds = float(simulator.cfg.max_seconds)
    return [
        record(simulator.run_episode(gait.trajectory(np.array(x), seconds))) for x in chromosomes
    ]


@pytest.fixture(scope="module")
def recorded() -> dict:
    return json.loads(FIXTURE.read_text())


def engine_of(case: str) -> str:
    return case.split("_")[0]


def recorded_for(case: str, recorded: dict) -> tuple[list[dict], str | None]:
    """The episodes recorded under the installed engine version, and None; or, when the fixture
    has none, those of the fixture's main versions and the installed version's name."""
    engine = engine_of(case)
    installed = versions.installed(engine)
    if installed == recorded["versions"][engine]:
        return recorded["episodes"][case], None
    other = recorded["other_versions"].get(f"{engine} {installed}")
    if other is not None:
        return other[case], None
    return recorded["episodes"][case], f"{engine} {installed}"


def differences(got: dict, expected: dict) -> list[str]:
    """The fields of one episode that differ beyond :data:`EXACT` and :data:`TOLERANCE`."""
    out = [
        f"{key}: {got[key]!r} != {expected[key]!r}" for key in EXACT if got[key] != expected[key]
    ]
    flat_got = {**got, **got["extra"]}
    flat_expected = {**expected, **expected["extra"]}
    compared = OF_A_FALL if expected["termination"] == "fell" else TOLERANCE
    for key in compared:
        tolerance = TOLERANCE[key]
        if flat_got[key] is None or flat_expected[key] is None:
            if flat_got[key] != flat_expected[key]:
                out.append(f"{key}: {flat_got[key]!r} != {flat_expected[key]!r}")
            continue
        a, b = np.asarray(flat_got[key], float), np.asarray(flat_expected[key], float)
        gap = float(np.max(np.abs(a - b))) if a.shape == b.shape else math.inf
        if not gap <= tolerance:
            out.append(f"{key} differs by {gap:.3g} (tolerance {tolerance:g})")
    return out


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_episodes_equal_the_recorded_ones(case, recorded):
    """Bit for bit under an engine version the fixture recorded (floats compared exactly: JSON
    keeps a float's repr); under another, the same endings within :data:`TOLERANCE`, with a
    warning that names the versions."""
    expected, unrecorded = recorded_for(case, recorded)
    got = simulate(case, recorded["chromosomes"])
    if unrecorded is None:
        assert got == expected
        return
    named = (
        f"{unrecorded} installed, the fixture has {engine_of(case)} "
        + (recorded["versions"][engine_of(case)])
    )
    warnings.warn(f"{case}: compared within tolerance, not bit for bit: {named}", stacklevel=1)
    found = {i: differences(g, e) for i, (g, e) in enumerate(zip(got, expected, strict=True))}
    found = {i: lines for i, lines in found.items() if lines}
    assert not found, f"{case} under {named}: " + "; ".join(
        f"chromosome {i}: {', '.join(lines)}" for i, lines in found.items()
    )


def test_a_changed_episode_is_named_with_its_field():
    """The tolerant comparison finds a changed ending and a distance beyond its tolerance."""
    recorded_episodes = json.loads(FIXTURE.read_text())["episodes"]["mujoco"]
    episode = recorded_episodes[0]
    assert differences(episode, episode) == []
    moved = {**episode, "distance": episode["distance"] + 0.02, "termination": "timeout"}
    found = differences(moved, episode)
    assert found[0].startswith("termination: 'timeout'")
    assert found[1].startswith("distance differs by 0.02")
    nudged = {**episode, "distance": episode["distance"] + 1e-3}
    assert differences(nudged, episode) == []


def test_the_fixture_names_the_versions_it_was_recorded_with(recorded):
    """The fixture names the engine versions of each recording, and every recording holds every
    case of its engine, with the same endings as the main one."""
    assert {"drake", "mujoco", "numpy", "python"} <= set(recorded["versions"])
    for name, cases in recorded["other_versions"].items():
        engine = name.split()[0]
        assert set(cases) == {case for case in CASES if engine_of(case) == engine}
        for case, episodes in cases.items():
            main = recorded["episodes"][case]
            assert [e["termination"] for e in episodes] == [e["termination"] for e in main]


def test_the_recorded_episodes_cover_every_ending(recorded):
    """The fixture holds goals and falls in both engines, and timeouts, so equality means much."""
    endings = {
        case: {row["termination"] for row in rows} for case, rows in recorded["episodes"].items()
    }
    assert endings["drake"] == endings["mujoco"] == {"goal", "fell"}
    assert "timeout" in endings["drake_walk_ready_backward_euler"] | endings["mujoco_walk_ready"]
    distances = [row["distance"] for rows in recorded["episodes"].values() for row in rows]
    assert all(math.isfinite(distance) for distance in distances)


def ready_posture(**deltas: float) -> np.ndarray:
    """The walk-ready posture with ``deltas`` (rad) added to the named joints."""
    posture = WALK_READY.copy()
    for name, delta in deltas.items():
        posture[LEG_JOINTS.index(name)] += delta
    return posture


#: The right leg drawn up 2 cm: the left foot must stand, flat.
RIGHT_LEG_BENT = ready_posture(r_hip_pitch=-0.2, r_knee=0.4, r_ankle_pitch=-0.2)


def soles(simulator) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Each foot's sphere centre heights and z axis in the world, as the engine has them now."""
    if isinstance(simulator, DrakeSimulator):
        plant, context = simulator.plant, simulator.plant_context
        poses = [plant.EvalBodyPoseInWorld(context, foot) for foot in simulator.foot_bodies]
        heights = [
            X.multiply(c.T)[2] for X, c in zip(poses, simulator.foot_sphere_centers, strict=True)
        ]
        return heights, [X.rotation().matrix()[:, 2] for X in poses]
    data = simulator.data
    heights = [data.geom_xpos[geoms][:, 2] for geoms in simulator.foot_geoms]
    return heights, [data.xmat[foot].reshape(3, 3)[:, 2] for foot in simulator.foot_bodies]


@pytest.mark.parametrize(
    "engine,config", [(DrakeSimulator, drake_config), (MujocoSimulator, mujoco_config)]
)
@pytest.mark.parametrize("posture,right_lift", [(WALK_READY, 0.0), (RIGHT_LEG_BENT, 0.015)])
def test_reset_rests_the_robot_on_its_soles(engine, config, posture, right_lift):
    """After reset the lowest foot sphere touches the ground (no drop, no penetration), one sole
    is exactly flat and the torso is over x = y = 0. In the ready posture both soles lie within
    0.1 mm of the ground (its angles are rounded); with the right leg drawn up the left sole
    stands flat and the right foot hangs clear."""
    simulator = engine(config())
    simulator.reset(np.array(posture))
    heights, z_axes = soles(simulator)
    radius = simulator.foot_sphere_radius
    assert min(foot.min() for foot in heights) == pytest.approx(radius, abs=1e-12)
    flat = [np.allclose(z_axis, [0.0, 0.0, 1.0], rtol=0.0, atol=1e-12) for z_axis in z_axes]
    assert any(flat)
    np.testing.assert_allclose(simulator.read_state().base[:2], 0.0, atol=1e-12)
    left, right = heights
    if right_lift:
        assert flat[0]
        np.testing.assert_allclose(left, radius, atol=1e-12)
        assert right.min() > radius + right_lift
    else:
        np.testing.assert_allclose(np.concatenate(heights), radius, atol=1e-4)


def test_a_state_that_blows_up_fails_the_episode(tmp_path, monkeypatch):
    """An explicit servo far too stiff for its step: MuJoCo resets the diverging state and
    warns (in MUJOCO_LOG.TXT, kept out of the checkout), which the shared NaN check turns into
    a failed episode at the next stop."""
    monkeypatch.chdir(tmp_path)
    cfg = mujoco_config(
        integrator="euler",
        kp=1e9,
        kd=1e3,
        effort_limit=1e12,
        time_step=0.01,
        solref_timeconst=0.02,
        armature=1e-4,
        max_seconds=2.0,
    )
    gait = make_gait_model(default_gait_config())
    episode = MujocoSimulator(cfg).run_episode(gait.trajectory(gait.reference(), 2.0))
    assert episode.termination == "failed"
    assert episode.failure == "state became NaN before t = 0.250 s"
    assert "Nan, Inf or huge value in QACC" in (tmp_path / "MUJOCO_LOG.TXT").read_text()


@pytest.fixture(scope="module")
def plugins() -> dict:
    manager = make_plugin_manager()
    return {name: manager.get_plugin(name) for name in ("drake", "mujoco")}


class TestPluginHooks:
    """Each engine plugin's hooks, written out in its module, behave alike, gated by its name."""

    def test_each_registers_its_factory_and_schema(self, plugins):
        for name, plugin in plugins.items():
            simulators, configs = [], []
            plugin.gaitbench_register_simulators(register=lambda *a, out=simulators: out.append(a))
            plugin.gaitbench_register_configs(register=lambda *a, out=configs: out.append(a))
            assert simulators == [(name, plugin.make_simulator)]
            assert [(group, option) for group, option, _ in configs] == [("sim", f"{name}_schema")]

    def test_each_checks_only_its_own_sim_config(self, plugins):
        """MuJoCo's check refuses sim=mujoco with too soft a contact step; Drake's ignores it."""
        cfg = compose(["sim=mujoco", "sim.solref_timeconst=0.001"])
        plugins["drake"].gaitbench_check_config(cfg=cfg)
        with pytest.raises(ValueError, match=r"sim\.solref_timeconst"):
            plugins["mujoco"].gaitbench_check_config(cfg=cfg)

    def test_each_fills_only_its_own_legacy_keys(self, plugins):
        """A logged Drake run without the armature keys gets Drake's legacy values only."""
        cfg = OmegaConf.create({"sim": {"plugin": "drake", "time_step": 0.008}})
        plugins["mujoco"].gaitbench_upgrade_run_config(cfg=cfg)
        assert "armature" not in cfg.sim
        plugins["drake"].gaitbench_upgrade_run_config(cfg=cfg)
        assert (cfg.sim.armature, cfg.sim.servo_discretization) == (0.0, "backward_euler")


def capture() -> None:
    """Write the fixture: the reference and four copies with noise of 5 % of each bound width,
    under the installed (locked) versions, which become the fixture's main ones."""
    gait = make_gait_model(default_gait_config())
    reference, lower, upper = gait.reference(), gait.layout.lower, gait.layout.upper
    rng = np.random.default_rng(0)
    noisy = [reference + rng.normal(size=reference.size) * 0.05 * (upper - lower) for _ in range(4)]
    chromosomes = [reference.tolist()] + [np.clip(x, lower, upper).tolist() for x in noisy]
    episodes = {case: simulate(case, chromosomes) for case in CASES}
    recorded_with = {name: versions.installed(name) for name in ("numpy", "drake", "mujoco")}
    recorded_with["python"] = platform.python_version()
    fixture = {"versions": recorded_with, "chromosomes": chromosomes, "episodes": episodes}
    FIXTURE.write_text(json.dumps({**fixture, "other_versions": {}}, indent=1))


def add_installed_versions() -> None:
    """Add the episodes of each installed engine whose version is not the fixture's main one
    (e.g. drake 1.58 on Python 3.12) as a recording of its own."""
    fixture = json.loads(FIXTURE.read_text())
    for engine in ("drake", "mujoco"):
        installed = versions.installed(engine)
        if installed != fixture["versions"][engine]:
            fixture["other_versions"][f"{engine} {installed}"] = {
                case: simulate(case, fixture["chromosomes"])
                for case in CASES
                if engine_of(case) == engine
            }
    FIXTURE.write_text(json.dumps(fixture, indent=1))


if __name__ == "__main__":
    import sys

    add_installed_versions() if "--add-installed-versions" in sys.argv else capture()
