"""Evaluators give equal numbers serial, in processes and on Ray; a killed worker costs nothing."""

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from gaitbench import plugins
from gaitbench.config import compose
from gaitbench.testing import processes_with

SHORT = ["sim.max_seconds=2.0"]


@pytest.fixture(scope="module")
def population() -> np.ndarray:
    """The reference gait and five individuals around it, as the default init draws them."""
    cfg = compose(SHORT)
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    return gait.initial_population(6, np.random.default_rng(3))


def evaluate(name: str, chromosomes: np.ndarray, *extra: str) -> list:
    cfg = compose([*SHORT, f"evaluator={name}", *extra])
    evaluator = plugins.get("evaluator", name)(cfg)
    try:
        return evaluator.evaluate(chromosomes)
    finally:
        evaluator.close()


def numbers(evaluations) -> list[tuple]:
    return [(e.fitness, e.distance, e.lateral_drift, e.termination) for e in evaluations]


@pytest.fixture(scope="module")
def serial_results(population):
    return evaluate("serial", population)


@pytest.mark.slow
class TestSameNumbersEverywhere:
    def test_process_pool_matches_serial(self, population, serial_results):
        """Two worker processes give bit-identical fitness, distance and drift, in order."""
        assert numbers(evaluate("process", population, "evaluator.workers=2")) == numbers(
            serial_results
        )

    @pytest.mark.xdist_group("ray")
    def test_ray_matches_serial(self, population, serial_results):
        """Two Ray actors on a local Ray give the same numbers as one process."""
        assert numbers(evaluate("ray", population, "evaluator.workers=2")) == numbers(
            serial_results
        )


@pytest.mark.slow
class TestWorkerFaults:
    def test_killed_worker_is_replaced_and_its_episode_retried(self, population):
        """SIGKILL of a busy worker: the pool is rebuilt and every result arrives unchanged."""
        longer = ["sim.max_seconds=8.0"]
        expected = evaluate("serial", population, *longer)
        cfg = compose([*SHORT, *longer, "evaluator=process", "evaluator.workers=2"])
        evaluator = plugins.get("evaluator", "process")(cfg)
        try:
            evaluator.evaluate(population[:2])  # workers up and warm
            victims = list(evaluator.pool._processes)
            results = {}
            # Three copies of the population keep both workers busy well past the kill.
            batch = np.vstack([population] * 3)
            worker = threading.Thread(target=lambda: results.update(out=evaluator.evaluate(batch)))
            worker.start()
            time.sleep(0.2)
            os.kill(victims[0], signal.SIGKILL)
            worker.join(timeout=300)
            assert numbers(results["out"]) == numbers(expected) * 3
            assert victims[0] not in evaluator.pool._processes
        finally:
            evaluator.close()


@pytest.mark.slow
def test_episode_over_the_wall_clock_limit_fails_alone(population):
    """An episode past `episode_timeout` fails with its reason; the pool lives on."""
    cfg = compose([*SHORT, "evaluator=process", "evaluator.workers=2", "sim.max_seconds=15"])
    evaluator = plugins.get("evaluator", "process")(cfg)
    try:
        evaluator.evaluate(population[:2])  # warm: the limit is about episodes, not start-up
        evaluator.timeout = 0.01
        hung = evaluator.evaluate(population[:1])
        assert hung[0].failed and "wall clock" in hung[0].failure
        evaluator.timeout = 300.0
        assert not any(e.failed for e in evaluator.evaluate(population[:2]))
    finally:
        evaluator.close()


@pytest.mark.slow
def test_sweep_jobs_share_workers_with_the_results_of_their_own(cli, quick, tmp_path, store):
    """The jobs of a multirun share one pool (workers keep their pipelines), and each job's
    result is bit-identical to the same job run alone; no worker outlives the sweep."""
    import json
    import uuid

    from mlflow.tracking import MlflowClient

    serial = [override for override in quick if override != "evaluator=serial"]
    job = [*serial, "evaluator=process", "evaluator.workers=2", "finish.replay=false"]
    marker = f"GAITBENCH_TEST_MARK={uuid.uuid4()}"
    key, value = marker.split("=")
    sweep = cli(
        ["--multirun", "seed=0,1", "optimizer=ga2,ga4", *job, f"tracker.tracking_uri={store}"],
        tmp_path,
        timeout=900,
        env={key: value},
    )
    assert sweep.returncode == 0, sweep.stderr[-3000:]
    assert processes_with(marker) == [], "a worker outlived the sweep"
    client = MlflowClient(store)
    runs = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    for child in [r for r in runs if "mlflow.parentRunId" in r.data.tags]:
        seed, optimizer = child.data.tags["seed"], child.data.tags["optimizer"]
        alone = tmp_path / f"alone-{optimizer}-{seed}"
        single = cli(
            [
                f"seed={seed}",
                f"optimizer={optimizer}",
                *job,
                f"output_dir={alone}",
                f"tracker.tracking_uri=sqlite:///{tmp_path}/alone.db",
            ],
            tmp_path,
        )
        assert single.returncode == 0, single.stderr[-3000:]
        swept = json.loads(
            (Path(child.data.tags["gaitbench.output_dir"]) / "best_chromosome.json").read_text()
        )
        expected = json.loads((alone / "best_chromosome.json").read_text())
        for best in (swept, expected):
            best["evaluation"].pop("wall_seconds")  # the one figure that is a measurement
        assert swept == expected
