"""The true value (``sim.final_time_step``, ``final.*``): real Drake runs, a real MLflow store,
the held-out worlds it is scored in, and bad input refused in one line."""

import json

import numpy as np
import pytest
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf

from gaitbench.config import compose
from gaitbench.evaluation import EvaluationPipeline
from gaitbench.final import candidates
from gaitbench.results import schema
from gaitbench.run import check_config, generation_worlds
from gaitbench.world import NOMINAL, held_out_worlds


@pytest.mark.slow
def test_the_true_value_is_in_the_metrics_and_the_summary(cli, quick, tmp_path, store):
    """A run at 8 ms with ``final.worlds=2 sim.final_top_k=2`` logs the true value of its best
    gait: the mean fitness and survival share of its two held-out worlds at 2 ms, which equal
    fresh 2 ms episodes of the logged best genes in those worlds; 4 episodes in all; the old
    final/* metrics are no longer written; the summary shows it beside the value as optimised."""
    final = ["sim.final_time_step=0.002", "sim.final_top_k=2", "final.worlds=2"]
    out = cli(
        [*quick, *final, f"tracker.tracking_uri={store}", f"output_dir={tmp_path}/out"], tmp_path
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "true value (2 worlds at 2 ms)" in out.stderr
    client = MlflowClient(store)
    experiment = client.get_experiment_by_name("gaitbench").experiment_id
    (run,) = client.search_runs([experiment])
    metrics = run.data.metrics
    assert metrics[schema.TRUE_TIME_STEP] == 0.002
    assert (metrics[schema.TRUE_WORLDS], metrics[schema.TRUE_EPISODES]) == (2, 4)
    assert metrics[schema.TRUE_WALL_SECONDS] > 0
    assert not [name for name in metrics if name.startswith("final/")]

    best = json.loads((tmp_path / "out" / "best_chromosome.json").read_text())
    cfg = compose([*quick, *final])
    worlds = held_out_worlds(cfg)
    assert len(worlds) == 2 and NOMINAL not in worlds
    pipeline = EvaluationPipeline(compose([*quick, "sim.time_step=0.002"]))
    again = [pipeline.evaluate(np.array(list(best["genes"].values())), w) for w in worlds]
    assert metrics[schema.TRUE_FITNESS] == pytest.approx(np.mean([e.fitness for e in again]))
    survived = np.mean([e.termination in ("goal", "timeout") for e in again])
    assert metrics[schema.TRUE_SURVIVAL] == survived
    assert metrics[schema.FINAL_BEST] == best["fitness"]


def test_held_out_worlds_pair_runs_and_are_none_of_the_runs_own():
    """The held-out worlds depend on the problem seed alone: the same for every optimiser on
    that seed (so their true values pair), again the same when drawn again, other ones on
    another seed, and none of them a world any generation of the run is evaluated in. The
    small ranges: friction around ``sim.friction``, servo gains and start posture."""
    perturbed = ["world=perturbed", "world.resample=generation"]
    ga2 = compose(["optimizer=ga2", "seed=3", "final.worlds=8", *perturbed])
    de = compose(["optimizer=de", "seed=3", "final.worlds=8", *perturbed])
    worlds = held_out_worlds(ga2)
    assert worlds == held_out_worlds(de) == held_out_worlds(ga2)
    assert len(set(worlds)) == 8
    assert not set(worlds) & set(held_out_worlds(compose(["seed=4", *perturbed])))
    run_worlds = {w for g in range(1, 51) for w in generation_worlds(ga2, g)}
    assert not run_worlds & set(worlds)

    nominal = held_out_worlds(compose(["sim.friction=0.8"]))
    assert all(0.8 * 0.95 <= w.friction <= 0.8 * 1.05 for w in nominal)
    assert all(0.95 <= w.kp_scale <= 1.05 and 0.95 <= w.kd_scale <= 1.05 for w in nominal)
    assert all(len(w.posture_offset) == 12 and not w.pushes for w in nominal)
    # A problem whose worlds vary a key keeps its range: world=perturbed's gains, +-20 %.
    assert max(abs(w.kp_scale - 1) for w in worlds) > 0.05
    # A config from before the section (an old store's) gets the defaults for what it lacks.
    old = OmegaConf.to_container(compose(["optimizer=ga2", "seed=3", *perturbed]))
    del old["final"]
    assert held_out_worlds(OmegaConf.merge(OmegaConf.create(old), {"final": {"worlds": 8}})) == (
        worlds
    )
    # An engine setting that cannot apply the gains runs once they are off.
    check_config(
        compose(["sim.servo=spring_damper", "final.kp_scale=[1,1]", "final.kd_scale=[1,1]"])
    )


@pytest.mark.parametrize(
    "override,line",
    [
        (
            "final.kp_scale=[0,1]",
            "final.kp_scale=[0.0, 1.0] is out of range; allowed: [low, high] with 0 < low <= high",
        ),
        ("final.worlds=0", "final.worlds=0 is out of range; allowed: >= 1"),
        (
            "sim.servo=spring_damper",
            "final.kp_scale=[0.95, 1.05] cannot be applied by sim=drake with these sim settings; "
            "it applies: friction, payload, mass_scale, push_lateral, push_frontal, slope_deg, "
            "posture_noise; set final.kp_scale=[1.0, 1.0]",
        ),
        (
            "sim.final_time_step=0.05",
            "sim.final_time_step=0.05 is out of range; allowed: null or in (0, 0.02] s",
        ),
    ],
)
def test_a_bad_true_value_setting_is_refused_in_one_line(cli_here, tmp_path, store, override, line):
    out = cli_here([override, f"tracker.tracking_uri={store}"], tmp_path)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [f"gaitbench: error: {line}"]


def test_candidates_are_the_best_then_the_next_best_distinct_genomes():
    """Failed evaluations are skipped; the run's best comes first even on a tie; a genome
    evaluated twice (worlds redrawn each generation) counts once, with its better value."""
    from gaitbench.evaluation import Evaluation

    def evaluation(fitness, termination="timeout"):
        return Evaluation(fitness, termination, 0.0, 0.0, 1.0, 0.1)

    genomes = [np.full(3, float(i)) for i in range(4)]
    scored = [
        (genomes[0], evaluation(0.5)),
        (genomes[1], evaluation(0.9)),
        (genomes[2], evaluation(0.9)),
        (genomes[3], evaluation(0.0, "failed")),
        (genomes[0], evaluation(0.7)),
        (genomes[1], evaluation(0.2)),
    ]
    chosen = candidates(genomes[2], scored, 3)
    assert [c[0][0] for c in chosen] == [2.0, 1.0, 0.0]
    assert [c[1].fitness for c in chosen] == [0.9, 0.9, 0.7]
    assert [c[0][0] for c in candidates(genomes[2], scored, 1)] == [2.0]
