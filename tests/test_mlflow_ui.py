"""Who won, at a glance: what a job run and a sweep's parent run hold in MLflow, and what the
MLflow UI (a real ``mlflow server``, a real headless Chromium) shows of them."""

import html
import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from gaitbench.config import compose
from gaitbench.results import schema

CHROMIUM = Path("/usr/bin/chromium")
#: A run of seconds in MuJoCo.
QUICK = [
    "sim=mujoco",
    "optimizer.pop_size=4",
    "optimizer.generations=2",
    "sim.max_seconds=1.0",
    "evaluator=serial",
    "final.worlds=2",
]
#: The params a comparison of runs needs: what differs between optimisers and what the run
#: store and the report read back.
NEEDED = {
    "seed",
    "optimizer.name",
    "optimizer.pop_size",
    "problem.name",
    "problem.targets",
    "budget.evaluations",
    "fitness.plugin",
    "sim.plugin",
    "sim.time_step",
    "sim.max_seconds",
    "gait.init.kind",
}


@pytest.mark.parametrize(
    "optimizer", ["ga1", "ga2", "ga3", "ga4", "cmaes", "de", "pso", "random", "resample"]
)
def test_every_optimizer_logs_few_params_with_what_a_comparison_needs(optimizer):
    from gaitbench_plugins.mlflow.tracker import flatten
    from omegaconf import OmegaConf

    cfg = compose([f"optimizer={optimizer}", "sim=mujoco"])
    flat = flatten(OmegaConf.to_container(cfg, resolve=True))
    params = schema.run_params(flat)
    assert len(params) <= schema.MAX_PARAMS
    assert NEEDED - {"optimizer.name"} <= set(params)
    assert "None" not in params.values()
    assert not any(key.startswith(("tracker.", "evaluator.", "output_dir")) for key in params)


@pytest.mark.slow
def test_a_job_run_logs_few_params_grouped_metrics_and_no_nan(cli, store, tmp_path):
    done = cli([*QUICK, "optimizer=ga4", f"tracker.tracking_uri={store}"], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    client = MlflowClient(store)
    (run,) = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    params = run.data.params
    assert len(params) <= schema.MAX_PARAMS and NEEDED <= set(params)
    assert params["optimizer.name"] == "ga4"
    metrics = run.data.metrics
    assert all(math.isfinite(value) for value in metrics.values())
    groups = {key.split("/")[0] for key in metrics}
    # "true": the true value, which MuJoCo scores at its own 2 ms by default.
    assert groups == {"fitness", "population", "budget", "time", "gait", "true"}
    assert metrics[schema.REACHED_GOAL] in (0.0, 1.0)
    assert (schema.GOAL_TIME in metrics) == (metrics[schema.REACHED_GOAL] == 1.0)
    steps = [m.step for m in client.get_metric_history(run.info.run_id, schema.BEST)]
    assert steps == [1, 2]  # the generation
    assert schema.CONFIG in {a.path for a in client.list_artifacts(run.info.run_id)}
    # The artifacts path printed whole, on one line, whatever the terminal's width.
    folder = run.data.tags["gaitbench.output_dir"]
    assert f"artifacts: {folder}\n" in done.stdout + done.stderr


def test_a_store_logged_under_the_old_names_is_read_under_the_new(tmp_path):
    """Runs logged before the metric groups (docs/results/) read as they always did."""
    from gaitbench_plugins.mlflow.store import MlflowRunStore
    from mlflow.entities import Metric

    uri = f"sqlite:///{tmp_path}/mlflow.db"
    client = MlflowClient(uri)
    experiment = client.create_experiment("old")
    run = client.create_run(experiment, tags={"optimizer": "ga2", "seed": "0"})
    run_id = run.info.run_id
    curve = [0.3, 0.5, 0.5]
    history = [
        Metric(name, value - offset, 0, step)
        for step, value in enumerate(curve, start=1)
        for name, offset in (("best_fitness", 0.0), ("max_fitness", 0.0), ("min_fitness", 0.2))
    ]
    history += [Metric("best_fitness_by_evaluations", v, 0, 4 * s) for s, v in enumerate(curve)]
    final = {"final_best_fitness": 0.5, "best_distance": 0.8, "run_wall_seconds": 3.0}
    history += [Metric(name, value, 0, 0) for name, value in final.items()]
    client.log_batch(run_id, metrics=history)
    client.set_terminated(run_id)

    (record,) = MlflowRunStore({}, uri).sweep("old").runs
    assert record.metric(schema.FINAL_BEST) == 0.5
    assert record.metric(schema.DISTANCE) == 0.8
    assert record.metric("final_best_fitness") == 0.5  # an old name still reads
    assert record.curves[schema.BEST].tolist() == curve
    assert record.curves[schema.MIN].tolist() == pytest.approx([0.1, 0.3, 0.3])
    assert record.anytime[1].tolist() == curve
    assert schema.FINAL_BEST in record.final and "final_best_fitness" not in record.final


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _get(url: str) -> dict:
    with urllib.request.urlopen(url, timeout=30) as response:
        return json.load(response)


def _rendered(url: str, profile: Path) -> str:
    """The text of the page headless Chromium renders at ``url``."""
    page = subprocess.run(
        [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run"]
        + ["--disable-background-networking", "--disable-component-update"]
        + [f"--user-data-dir={profile}", "--window-size=1400,1000"]
        + ["--virtual-time-budget=30000", "--dump-dom", url],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert page.returncode == 0, page.stderr[-2000:]
    return html.unescape(re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", page.stdout)))


@pytest.mark.slow
@pytest.mark.skipif(
    not CHROMIUM.is_file(), reason="/usr/bin/chromium is absent (Debian package chromium)"
)
def test_the_mlflow_ui_shows_the_sweeps_answer_on_its_parent_run(cli, store, tmp_path):
    """A 2 x 2 sweep; a real ``mlflow server`` on its store: the parent run has the sweep's
    overrides as params, ``summary/<optimiser>/...`` metrics and the verdict as its
    description, through the REST API and on the page Chromium renders; the address the
    sweep prints opens the sweep's jobs grouped by optimiser."""
    done = cli(
        ["--multirun", *QUICK, "problem=paper", "budget.evaluations=8"]
        + ["optimizer=ga2,ga4", "seed=0,1", f"tracker.tracking_uri={store}"],
        tmp_path,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    parent_id = re.search(r"MLflow parent run (\w+)", done.stdout).group(1)
    port = _free_port()
    server = subprocess.Popen(
        [sys.executable, "-m", "mlflow", "server", "--backend-store-uri", store]
        + ["--host", "127.0.0.1", "--port", str(port), "--workers", "1"],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        for _ in range(120):
            try:
                urllib.request.urlopen(f"{base}/health", timeout=2).close()
                break
            except OSError:
                time.sleep(1)
        run = _get(f"{base}/api/2.0/mlflow/runs/get?run_id={parent_id}")["run"]
        metrics = {m["key"]: m["value"] for m in run["data"]["metrics"]}
        params = {p["key"]: p["value"] for p in run["data"]["params"]}
        tags = {t["key"]: t["value"] for t in run["data"]["tags"]}
        assert params["optimizer"] == "ga2,ga4" and params["seed"] == "0,1"
        for optimizer in ("ga2", "ga4"):
            assert metrics[schema.summary_metric(optimizer, "seeds")] == 2
            mean = metrics[schema.summary_metric(optimizer, "final_best_fitness_mean")]
            assert (
                0 < mean <= metrics[schema.summary_metric(optimizer, "final_best_fitness_ci_high")]
            )
            assert 0 <= metrics[schema.summary_metric(optimizer, "success_rate")] <= 1
        note = tags["mlflow.note.content"]
        sentence = note.split("\n\n")[0]
        assert "Final: the sweep ended with 4 finished jobs" in note
        # Two seeds cannot separate two optimisers (smallest attainable p = 0.5).
        assert sentence.startswith("**No winner is detectable** on **paper**")
        assert tags["gaitbench.winner"] == "none detectable"
        assert sentence.replace("**", "") in done.stdout

        parent_page = f"{base}/#/experiments/{run['info']['experiment_id']}/runs/{parent_id}"
        text = _rendered(parent_page, tmp_path / "profile")
        assert "summary/ga4/final_best_fitness_mean" in text
        assert "summary/ga2/success_rate" in text
        assert "No winner is detectable on paper" in re.sub(r" ([:,.])", r"\1", text)

        # The address the sweep prints opens its jobs grouped by optimiser, with the columns.
        address = re.search(r"then open http://127.0.0.1:5000/(\S+)", done.stdout).group(1)
        assert "viewStateShareKey=" in address
        text = _rendered(f"{base}/{address}", tmp_path / "profile-view")
        assert "Group: ga2" in text and "Group: ga4" in text
        assert "4 matching runs" in text  # the jobs, not the parent
        assert "Sort: true/fitness" in text
        for column in ("true/fitness", "true/survival", "fitness/final_best", "optimizer.name"):
            assert column in text
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=30)
