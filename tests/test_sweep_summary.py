"""A sweep's answer is computed once, by the core, and handed to every tracker through
``gaitbench_sweep_summary``: a plugin of this test's own receives what the MLflow parent run
records."""

from __future__ import annotations

import pytest
from mlflow.tracking import MlflowClient

from gaitbench import plugins, sweep
from gaitbench.hookspecs import hookimpl


class SummaryRecorder:
    """A plugin that keeps every summary the core hands out, with its ``final``."""

    def __init__(self) -> None:
        self.handed: list[tuple[bool, sweep.SweepSummary]] = []

    @hookimpl
    def gaitbench_sweep_summary(self, config, summary, final) -> None:
        self.handed.append((final, summary))


@pytest.fixture
def recorder():
    plugin = SummaryRecorder()
    manager = plugins.plugin_manager()
    manager.register(plugin)
    yield plugin
    manager.unregister(plugin)


@pytest.mark.slow
def test_every_tracker_gets_the_summary_the_parent_records(
    cli_here, quick, tmp_path, store, recorder, monkeypatch
):
    """With no throttle, a light summary after each job, then the final one once, before the
    sweep ends: the same winner, name and metrics as the MLflow parent run's."""
    monkeypatch.setattr(sweep, "PUBLISH_EVERY", 0.0)
    out = cli_here(
        [
            "--multirun",
            "optimizer=ga1,ga4",
            "seed=0",
            *quick,
            f"tracker.tracking_uri={store}",
            f"hydra.sweep.dir={tmp_path}/sweep",
        ],
        tmp_path,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert [(final, summary.finished) for final, summary in recorder.handed] == [
        (False, 1),
        (False, 2),
        (True, 2),
    ]
    answer = recorder.handed[-1][1].answer
    client = MlflowClient(store)
    experiment = client.get_experiment_by_name("gaitbench").experiment_id
    (parent,) = client.search_runs([experiment], "tags.`gaitbench.sweep_dir` != ''")
    tags, metrics = parent.data.tags, parent.data.metrics
    assert tags["gaitbench.winner"] == (answer.winner or "none detectable")
    assert tags["gaitbench.ranked_by"] == answer.key
    assert tags["mlflow.runName"].endswith(f" on {answer.problem}")
    assert tags["mlflow.note.content"].startswith(answer.sentence)
    assert "Final: the sweep ended with 2 finished jobs" in tags["mlflow.note.content"]
    assert metrics == pytest.approx(answer.metrics)
    assert parent.info.status == "FINISHED"
    assert answer.sentence.replace("**", "") in out.stdout
