"""The final re-evaluation (``sim.final_time_step``): real Drake runs, a real MLflow store, the
report read back from it, and the report's ranking when the two steps disagree."""

import json

import numpy as np
import pytest
from mlflow.tracking import MlflowClient

from gaitbench.config import compose
from gaitbench.evaluation import EvaluationPipeline
from gaitbench.final import candidates
from gaitbench.results import schema


@pytest.mark.slow
def test_final_time_step_is_in_the_metrics_the_summary_and_the_report(cli, quick, tmp_path, store):
    """A run at 8 ms with ``sim.final_time_step=0.002 sim.final_top_k=2`` logs the step, the
    two episodes and the best gait's fitness at 2 ms, which equals a fresh 2 ms episode of
    the logged best genes; the summary and the report (from the store) show both values."""
    final = ["sim.final_time_step=0.002", "sim.final_top_k=2"]
    out = cli(
        [*quick, *final, f"tracker.tracking_uri={store}", f"output_dir={tmp_path}/out"], tmp_path
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "best fitness at 2 ms" in out.stderr
    client = MlflowClient(store)
    experiment = client.get_experiment_by_name("gaitbench").experiment_id
    (run,) = client.search_runs([experiment])
    metrics = run.data.metrics
    assert metrics[schema.FINAL_TIME_STEP] == 0.002
    assert metrics[schema.FINAL_EPISODES] == 2
    assert metrics[schema.FINAL_WALL_SECONDS] > 0
    assert metrics[schema.FAITHFUL_GAP] == pytest.approx(
        metrics[schema.FAITHFUL_BEST_FITNESS] - metrics[schema.FINAL_BEST]
    )
    assert metrics[schema.FAITHFUL_TOP_FITNESS] >= metrics[schema.FAITHFUL_BEST_FITNESS]

    best = json.loads((tmp_path / "out" / "best_chromosome.json").read_text())
    cfg = compose([*quick, "sim.time_step=0.002"])
    again = EvaluationPipeline(cfg).evaluate(np.array(list(best["genes"].values())))
    assert again.fitness == metrics[schema.FAITHFUL_BEST_FITNESS]
    assert again.distance == metrics[schema.FAITHFUL_BEST_DISTANCE]

    report = cli(
        ["report", "gaitbench", "--tracking-uri", store, "--out", str(tmp_path / "report")],
        tmp_path,
    )
    assert report.returncode == 0, report.stderr[-3000:]
    text = (tmp_path / "report" / "report.md").read_text()
    section = text.split("## Final re-evaluation at a faithful time step")[1].split("\n## ")[0]
    (row,) = [line for line in section.splitlines() if line.startswith("| ga4")]
    cells = [cell.strip() for cell in row.strip("|").split("|")]
    assert cells[1:3] == ["1/1", "8 / 2"]
    assert float(cells[3]) == pytest.approx(metrics[schema.FINAL_BEST], abs=5e-4)
    assert float(cells[4]) == pytest.approx(metrics[schema.FAITHFUL_BEST_FITNESS], abs=5e-4)


def test_a_bad_final_time_step_is_refused_in_one_line(cli, tmp_path, store):
    out = cli(["sim.final_time_step=0.05", f"tracker.tracking_uri={store}"], tmp_path)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "gaitbench: error: sim.final_time_step=0.05 is out of range; allowed: null or in "
        "(0, 0.02] s"
    ]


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
