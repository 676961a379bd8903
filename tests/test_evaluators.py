"""Evaluators give equal numbers serial, in processes and on Ray; a killed worker costs nothing."""

import os
import signal
import threading
import time

import numpy as np
import pytest

from gaitbench import plugins
from gaitbench.config import compose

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
            worker = threading.Thread(
                target=lambda: results.update(out=evaluator.evaluate(population))
            )
            worker.start()
            time.sleep(0.2)
            os.kill(victims[0], signal.SIGKILL)
            worker.join(timeout=300)
            assert numbers(results["out"]) == numbers(expected)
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
