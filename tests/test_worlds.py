"""Perturbed worlds: both engines apply every world key in the expected direction,
the nominal world is the episode of before, K-world runs spread over the process evaluator's
workers, and a K-world run resumes bit-identically.

Episodes are 4 s of the reference gait (it walks about 0.57 m in both engines).
"""

import csv
import json
import math

import numpy as np
import pytest
from omegaconf import OmegaConf

from gaitbench import testing
from gaitbench.config import compose
from gaitbench.evaluation import Evaluation, EvaluationPipeline, combine
from gaitbench.run import ConfigError, check_config, generation_worlds, run
from gaitbench.world import NOMINAL, World, aggregate, draw_worlds, held_out_worlds

SECONDS = 4.0
ENGINES = ("drake", "mujoco")


@pytest.fixture(scope="module", params=ENGINES)
def pipeline(request) -> EvaluationPipeline:
    return EvaluationPipeline(compose([f"sim={request.param}", f"sim.max_seconds={SECONDS}"]))


def record(episode) -> dict:
    return {
        "termination": episode.termination,
        "distance": episode.distance,
        "lateral_drift": episode.lateral_drift,
        "tracking_rms": episode.tracking_rms,
        "path": episode.base_path.tolist(),
    }


def mean_height(episode) -> float:
    return float(np.mean(episode.base_path[:, 3]))


def slope(degrees: float) -> World:
    tilt = math.radians(degrees)
    return World(gravity=(9.81 * math.sin(tilt), 0.0, -9.81 * math.cos(tilt)))


class TestEachPerturbationOnTheReferenceGait:
    """The expected direction, in each engine (the fixture runs every test in both)."""

    def test_nominal_world_walks_without_falling(self, pipeline):
        episode = pipeline.episode(pipeline.gait.reference())
        assert episode.termination == "timeout" and episode.distance > 0.5

    def test_slippery_ground_shortens_the_walk(self, pipeline):
        x = pipeline.gait.reference()
        nominal, ice = pipeline.episode(x), pipeline.episode(x, World(friction=0.05))
        assert ice.termination == "fell" or ice.distance < 0.85 * nominal.distance

    def test_large_lateral_push_topples_the_robot(self, pipeline):
        x = pipeline.gait.reference()
        shove = World(push_force=(0.0, 10.0), push_start=1.5, push_seconds=0.1)  # 1 N·s
        nudge = World(push_force=(0.0, 1.0), push_start=1.5, push_seconds=0.1)
        assert pipeline.episode(x, shove).termination == "fell"
        assert pipeline.episode(x, nudge).termination == "timeout"

    def test_payload_lowers_the_torso(self, pipeline):
        x = pipeline.gait.reference()
        nominal, loaded = pipeline.episode(x), pipeline.episode(x, World(payload=0.5))
        assert mean_height(loaded) < mean_height(nominal)

    def test_weaker_servos_sag_and_a_steep_slope_topples(self, pipeline):
        x = pipeline.gait.reference()
        nominal, soft = pipeline.episode(x), pipeline.episode(x, World(kp_scale=0.5))
        assert soft.termination == "fell" or mean_height(soft) < mean_height(nominal)
        assert pipeline.episode(x, slope(4.0)).termination == "fell"

    def test_nominal_after_perturbed_worlds_is_bit_identical(self, pipeline):
        """A world is undone at the next reset: the nominal episode is the one of before."""
        x = pipeline.gait.reference()
        before = record(pipeline.episode(x))
        for world in (
            World(friction=0.3, payload=0.4, mass_scale=1.1, kp_scale=0.7, kd_scale=1.3),
            World(effort_scale=0.5, push_force=(3.0, 3.0), push_start=1.0, push_seconds=0.1),
            World(posture_offset=(0.01,) * 12, gravity=slope(2.0).gravity),
        ):
            pipeline.episode(x, world)
        assert record(pipeline.episode(x)) == before
        assert record(pipeline.episode(x, NOMINAL)) == before


def test_worlds_are_drawn_from_the_seed_alone():
    cfg = compose(["world=perturbed", "world.samples=5"])
    first = generation_worlds(cfg, 1)
    assert first == generation_worlds(cfg, 7)  # resample=run: the same worlds all run
    assert len(set(first)) == 5 and not any(w.nominal for w in first)
    cfg.world.resample = "generation"
    assert generation_worlds(cfg, 1) != generation_worlds(cfg, 2)
    assert generation_worlds(cfg, 2) == generation_worlds(cfg, 2)
    cfg.seed = 1
    assert generation_worlds(cfg, 2) != draw_worlds(cfg.world, 0, 2, 0.008)
    assert generation_worlds(compose([]), 1) == [NOMINAL]
    logged_before_worlds = OmegaConf.create({"seed": 0, "sim": {"time_step": 0.008}})
    assert generation_worlds(logged_before_worlds, 1) == [NOMINAL]


def test_perturbed_worlds_stay_in_their_ranges():
    cfg = compose(["world=perturbed", "world.samples=200"])
    worlds = generation_worlds(cfg, 1)
    friction = [w.friction for w in worlds]
    assert 0.5 <= min(friction) and max(friction) <= 1.0
    assert max(w.payload for w in worlds) <= 0.2
    impulses = [np.hypot(*w.push_force) * w.push_seconds for w in worlds]
    assert max(impulses) <= math.hypot(0.3, 0.3) + 1e-9 and min(impulses) < 0.1
    tilts = [math.degrees(math.acos(-w.gravity[2] / 9.81)) for w in worlds]
    assert max(tilts) <= 2.0 + 1e-9
    starts = [w.push_start for w in worlds]
    assert 1.0 <= min(starts) and max(starts) <= 3.0


def test_aggregates():
    values = np.array([4.0, 1.0, 3.0, 2.0])
    assert aggregate(values, "mean", 0.25) == 2.5
    assert aggregate(values, "min", 0.25) == 1.0
    assert aggregate(values, "cvar", 0.5) == 1.5
    assert aggregate(values, "cvar", 1.0) == 2.5


def test_combined_evaluation_keeps_every_world():
    def evaluation(fitness, termination):
        return Evaluation(fitness, termination, fitness, 0.0, 4.0, 1.0)

    parts = [evaluation(0.6, "timeout"), evaluation(0.2, "fell"), evaluation(0.4, "goal")]
    combined = combine(parts, "min", 0.25)
    assert combined.fitness == 0.2 and combined.termination == "fell"
    assert combined.worlds_survived == pytest.approx(2 / 3)
    assert [o[0] for o in json.loads(combined.world_outcomes)] == [0.6, 0.2, 0.4]
    assert combine(parts[:1], "min", 0.25) is parts[0]


@pytest.mark.parametrize(
    "override,named",
    [
        ("world.friction=[-0.5,1.0]", "world.friction"),
        ("world.friction=[0.9,0.5]", "world.friction"),
        ("world.payload=[0.2]", "world.payload"),
        ("world.samples=0", "world.samples"),
        ("world.cvar_share=0", "world.cvar_share"),
        ("world.cvar_share=1.5", "world.cvar_share"),
        ("world.push_time=[1.0,3.95]", "world.push_time"),
        ("world.slope_deg=[0,30]", "world.slope_deg"),
    ],
)
def test_bad_world_is_refused_naming_the_key(override, named):
    cfg = compose(["world=perturbed", "sim.max_seconds=4", override])
    with pytest.raises(ConfigError) as raised:
        check_config(cfg)
    message = str(raised.value)
    assert message.startswith(named) and "\n" not in message


def test_engine_that_cannot_apply_a_key_refuses_it_at_start_up():
    from gaitbench.api import check_simulator_config, hookimpl
    from gaitbench.plugins import make_plugin_manager

    class Rigid:  # a simulator plugin that applies friction only
        @hookimpl
        def gaitbench_check_config(self, cfg):
            check_simulator_config(cfg, "rigid", lambda sim: None, ("friction",))

    plugin = Rigid()
    manager = make_plugin_manager()
    manager.register(plugin, name="rigid")
    cfg = compose(["world=perturbed", "sim.final_time_step=null"])  # no held-out worlds either
    cfg.sim.plugin = "rigid"
    with pytest.raises(ValueError, match=r"^world\.payload=.* cannot be applied by sim=rigid"):
        manager.hook.gaitbench_check_config(cfg=cfg)
    cfg.world = OmegaConf.merge(compose([]).world, {"friction": [0.5, 1.0]})
    manager.hook.gaitbench_check_config(cfg=cfg)


def K_WORLDS(folder, *extra):
    return compose(
        [
            "sim=mujoco",
            "sim.max_seconds=2",
            "world=perturbed",
            "world.samples=3",
            "world.push_time=[0.5,1.5]",
            "optimizer.pop_size=4",
            "optimizer.generations=3",
            "evaluator=process",
            "evaluator.workers=2",
            f"tracker.tracking_uri=sqlite:///{folder}/mlflow.db",
            f"output_dir={folder}/run",
            *extra,
        ]
    )


def test_k_worlds_run_in_parallel_and_resume_bit_identically(tmp_path):
    """K x pop_size episodes a generation through two worker processes; every world's outcome
    in evaluations.csv; a run cut in generation 2 and resumed equals the whole one, its true
    value too."""
    whole = run(K_WORLDS(tmp_path / "whole"))
    assert whole.evaluations_requested == 12
    # Each new chromosome is simulated once per world; cached ones not again.
    assert whole.episodes_simulated % 3 == 0 and 12 <= whole.episodes_simulated <= 36
    with (tmp_path / "whole" / "run" / "evaluations.csv").open() as file:
        rows = list(csv.DictReader(file))
    assert len(rows) == 12
    for row in rows:
        outcomes = json.loads(row["world_outcomes"])
        assert len(outcomes) == 3
        assert float(row["fitness"]) == pytest.approx(np.mean([o[0] for o in outcomes]))
        survived = np.mean([o[2] in ("goal", "timeout") for o in outcomes])
        assert float(row["worlds_survived"]) == pytest.approx(survived)
    assert len({row["world_outcomes"] for row in rows}) > 1

    with pytest.raises(KeyboardInterrupt):
        run(K_WORLDS(tmp_path / "cut"), extra_plugins=[testing.InterruptAfter(2)])
    resumed = run(compose([f"resume={tmp_path / 'cut' / 'run'}"]))
    assert resumed.best_chromosome.tobytes() == whole.best_chromosome.tobytes()
    assert [e.fitness for e in resumed.evaluations] == [e.fitness for e in whole.evaluations]
    assert [e.world_outcomes for e in resumed.evaluations] == [
        e.world_outcomes for e in whole.evaluations
    ]
    # The true value at the end (MuJoCo's default: 8 held-out worlds at 2 ms) is redone exactly.
    assert [e.fitness for e in resumed.finish.true_value.true] == [
        e.fitness for e in whole.finish.true_value.true
    ]


def test_the_true_value_of_a_k_world_run_is_the_mean_over_held_out_worlds(tmp_path):
    """With K worlds the true value scores each top gait in the same M held-out worlds, none of
    them a world of the run, drawn from the problem's own ranges (pushes, slopes), at the final
    step; its fitness is their mean whatever the run's aggregate, its survival their share."""
    cfg = K_WORLDS(
        tmp_path,
        "sim.final_time_step=0.0005",
        "sim.final_top_k=2",
        "final.worlds=3",
        "world.aggregate=min",
    )
    result = run(cfg)
    check = result.finish.true_value
    assert (check.worlds, check.episodes) == (3, 2 * 3)
    assert check.fast[0] == result.best_evaluation
    worlds = held_out_worlds(cfg)
    run_worlds = {w for generation in (1, 2, 3) for w in generation_worlds(cfg, generation)}
    assert len(worlds) == 3 and not run_worlds & set(worlds)
    assert all(w.pushes and w.gravity != NOMINAL.gravity for w in worlds)
    fine = EvaluationPipeline(compose(["sim=mujoco", "sim.max_seconds=2", "sim.time_step=0.0005"]))
    episodes = [fine.evaluate(result.best_chromosome, w) for w in worlds]
    best = check.true[0]
    assert best.fitness == pytest.approx(np.mean([e.fitness for e in episodes]), abs=1e-12)
    assert best.worlds_survived == np.mean([e.termination in ("goal", "timeout") for e in episodes])
    assert best.world_outcomes == combine(episodes, "mean", 1.0).world_outcomes


def test_cli_refuses_a_push_longer_than_the_episode_in_one_line(cli_here, tmp_path):
    result = cli_here(["world=perturbed", "sim.max_seconds=2"], cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "world.push_time=[1.0, 3.0]" in lines[0]
    assert "sim.max_seconds=2" in lines[0] and not (tmp_path / "mlflow.db").exists()


#: A 4-chromosome, 1-generation MuJoCo run of 3-s episodes: a real run whose best is mapped.
ONE_GENERATION = [
    "sim=mujoco",
    "optimizer.pop_size=4",
    "optimizer.generations=1",
    "sim.max_seconds=3",
    "evaluator=serial",
]


def one_generation_run(cli, tmp_path, store, *extra):
    """:data:`ONE_GENERATION` through the CLI into ``store``: the client, the tracked run and
    what the command printed."""
    from mlflow.tracking import MlflowClient

    overrides = [*ONE_GENERATION, *extra, f"tracker.tracking_uri={store}"]
    run = cli([*overrides, f"output_dir={tmp_path}/out"], cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    client = MlflowClient(store)
    (tracked,) = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    return client, tracked, run


ROBUSTNESS_FILES = {
    f"robustness/{n}" for n in ("robustness.csv", "robustness_map.png", "robustness_sweeps.png")
}


@pytest.mark.slow
def test_robustness_command_maps_a_real_run(cli, tmp_path, store):
    """A real MuJoCo run, then ``robustness <run id>`` on a small grid: the CSV, both figures
    and the survival metrics are logged to the run, the nominal cell is the run's own episode,
    and the hard cells go the expected way."""

    from gaitbench.results import schema

    client, tracked, _ = one_generation_run(cli, tmp_path, store)
    run_id = tracked.info.run_id
    grid = ["--friction", "0.05,1", "--push", "0,1", "--payload", "0,0.5", "--slope", "0,4"]
    mapped = cli(
        ["robustness", run_id, *grid, "--push-start", "1", "--evaluator", "serial"]
        + ["--tracking-uri", store],
        cwd=tmp_path,
    )
    assert mapped.returncode == 0, mapped.stderr
    metrics = client.get_run(run_id).data.metrics
    assert 0 <= metrics["robustness_survival_best"] <= 1
    assert 0 <= metrics["robustness_survival_reference"] <= 1
    names = {a.path for a in client.list_artifacts(run_id, "robustness")}
    assert names == ROBUSTNESS_FILES
    path = client.download_artifacts(run_id, "robustness/robustness.csv", str(tmp_path))
    with open(path) as file:
        rows = list(csv.DictReader(file))
    assert len(rows) == 2 * (2 * 2 * 2 + 2 + 2)

    def cell(gait, **where):
        return [r for r in rows if r["gait"] == gait and all(r[k] == v for k, v in where.items())]

    nominal = cell("best", sweep="map", friction="1.0", push="0.0")
    assert float(nominal[0]["fitness"]) == pytest.approx(metrics[schema.FINAL_BEST], abs=0)
    assert {r["termination"] for r in cell("reference", friction="1.0", push="1.0")} == {"fell"}
    assert cell("reference", sweep="slope", slope_deg="4.0")[0]["termination"] == "fell"

    bad = cli(["robustness", run_id, "--push-start", "9", "--tracking-uri", store], cwd=tmp_path)
    # (MLflow's download progress bar precedes it on stderr.)
    last = bad.stderr.strip().splitlines()[-1]
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert last.startswith("gaitbench robustness: error: --push-start=9: the push ends")


def test_robustness_map_at_the_end_of_a_run(cli, tmp_path, store):
    """``finish.robustness_map=true``: the run maps its own best gait on its evaluator and logs
    the CSV, both figures and the survival metrics with its other files."""

    from gaitbench.results import schema

    grid = ["robustness.friction=[0.05,1]", "robustness.push=[0,1]"]
    grid += ["robustness.payload=[0]", "robustness.slope_deg=[0]", "robustness.push_start=1"]
    client, tracked, done = one_generation_run(
        cli, tmp_path, store, "finish.robustness_map=true", *grid
    )
    metrics = tracked.data.metrics
    names = {a.path for a in client.list_artifacts(tracked.info.run_id, "robustness")}
    assert names == ROBUSTNESS_FILES
    with (tmp_path / "out" / "robustness" / "robustness.csv").open() as file:
        rows = list(csv.DictReader(file))
    assert len(rows) == 2 * (2 * 2 * 2 + 1 + 1)
    for gait in ("best", "reference"):
        mapped = [r for r in rows if r["gait"] == gait and r["sweep"] == "map"]
        share = np.mean([int(r["survived"]) for r in mapped])
        assert metrics[f"robustness_survival_{gait}"] == pytest.approx(share)
    best, reference = (metrics[f"robustness_survival_{g}"] for g in ("best", "reference"))
    assert "robustness map survived" in done.stderr
    assert f"best {best:.0%}, reference {reference:.0%}" in done.stderr
    # The nominal cell is the run's own episode of its best gait.
    (nominal,) = [r for r in rows if r["gait"] == "best" and r["sweep"] == "payload"]
    assert float(nominal["fitness"]) == metrics[schema.FINAL_BEST]


@pytest.mark.parametrize(
    ("override", "named"),
    [
        ("robustness.friction=[0,1]", "robustness.friction=[0.0, 1.0] is refused"),
        ("robustness.push=[]", "robustness.push=[] is refused"),
        ("robustness.push_start=14.95", "robustness.push_start=14.95: the push ends at 15.05 s"),
    ],
)
def test_a_bad_robustness_grid_is_refused_in_one_line(cli_here, tmp_path, override, named):
    result = cli_here([override, "finish.robustness_map=true"], cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0], result.stderr
    assert not (tmp_path / "mlflow.db").exists()


@pytest.mark.parametrize(
    ("flags", "named"),
    [
        (["--friction", "0,1"], "--friction=[0.0, 1.0] is refused"),
        (["--slope", "0,90"], "--slope=[0.0, 90.0] is refused; allowed: a non-empty list, each in"),
        (["--push-start=-1"], "--push-start=-1 is refused; allowed: >= 0"),
    ],
)
def test_the_robustness_command_refuses_a_bad_grid_in_one_line(cli_here, tmp_path, flags, named):
    result = cli_here(["robustness", "0123abcd", *flags], cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0], result.stderr
