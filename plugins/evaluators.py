"""Evaluators: how a population's episodes are spread over cores.

``serial`` runs them in this process; ``process`` (the default) keeps one worker
per core, each building its simulator once and reusing it for every episode;
``ray`` does the same with long-lived Ray actors, on a local or an existing cluster.
Workers receive plain config, chromosomes and worlds and return plain evaluations, so
the ``spawn`` start method works (pydrake objects never cross a process boundary). A batch is
(chromosome, world) pairs: with K worlds a generation is K x pop_size tasks for the workers.
"""

from __future__ import annotations

import json
import multiprocessing
import os
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gaitbench.checks import ranged
from gaitbench.evaluation import Evaluation, EvaluationPipeline
from gaitbench.hookspecs import hookimpl
from gaitbench.world import NOMINAL, World

#: Config sections that define an evaluation pipeline (gait model, simulator, fitness).
PIPELINE_SECTIONS = ("gait", "sim", "fitness")


@dataclass
class EvaluatorConfig:
    """How many workers, and how long one episode may take before it is abandoned."""

    plugin: str = "process"
    #: Workers; 0 means one per core (Ray: per cluster CPU), divided by the jobs a joblib
    #: launcher runs at once.
    workers: int = ranged(0, ge=0)
    #: Wall-clock seconds one episode may take before its worker is replaced.
    episode_timeout: float = ranged(300.0, gt=0)
    #: How worker processes start (``multiprocessing``): ``spawn`` starts each afresh, so no
    #: simulator state of the parent is inherited.
    start_method: str = ranged("spawn", choices=tuple(multiprocessing.get_all_start_methods()))
    #: Ray only: ``null`` starts a local Ray; ``auto`` or ``ray://host:10001`` joins a cluster.
    address: str | None = None


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def concurrent_jobs() -> int:
    """How many Hydra jobs run at once beside this one (joblib launcher), else 1."""
    try:
        from hydra.core.hydra_config import HydraConfig

        launcher = HydraConfig.get().launcher
    except (ImportError, ValueError):  # not inside a Hydra job
        return 1
    if "joblib" not in str(launcher.get("_target_", "")):
        return 1
    n_jobs = int(launcher.get("n_jobs") or -1)
    return available_cores() if n_jobs < 0 else n_jobs


def default_workers() -> int:
    """One worker per core, shared out between concurrent jobs so cores are not oversubscribed."""
    return max(1, available_cores() // concurrent_jobs())


def failed_evaluation(reason: str) -> Evaluation:
    return Evaluation(
        fitness=0.0,
        termination="failed",
        distance=0.0,
        lateral_drift=0.0,
        sim_seconds=0.0,
        wall_seconds=0.0,
        failure=reason,
        worlds_survived=0.0,
    )


class SerialEvaluator:
    """Every episode in this process, one after another: for debugging and tests."""

    def __init__(self, cfg: DictConfig) -> None:
        self.pipeline = EvaluationPipeline(cfg)

    def evaluate(
        self, chromosomes: np.ndarray, worlds: list[World] | None = None
    ) -> list[Evaluation]:
        worlds = worlds or [NOMINAL] * len(chromosomes)
        return [self.pipeline.evaluate(x, w) for x, w in zip(chromosomes, worlds, strict=True)]

    def close(self) -> None:
        """Nothing to release."""


#: The pipelines this worker process has built, by the config sections that define them
#: (:func:`pipeline_key`): the jobs of a sweep on one problem share one, another problem builds
#: its own once per worker.
_worker_pipelines: dict[str, EvaluationPipeline] = {}


def pipeline_sections(cfg: DictConfig) -> dict:
    """The parts of a run config an evaluation pipeline is built from."""
    plain = OmegaConf.to_container(cfg, resolve=True)
    return {key: plain[key] for key in PIPELINE_SECTIONS}


def pipeline_key(sections: dict) -> str:
    return json.dumps(sections, sort_keys=True)


def worker_pipeline(key: str, sections: dict) -> EvaluationPipeline:
    """This process's pipeline for ``sections``, built on first use."""
    pipeline = _worker_pipelines.get(key)
    if pipeline is None:
        pipeline = _worker_pipelines[key] = EvaluationPipeline(OmegaConf.create(sections))
    return pipeline


def _evaluate_in_worker(
    key: str, sections: dict, chromosome: np.ndarray, world: World = NOMINAL
) -> Evaluation:
    return worker_pipeline(key, sections).evaluate(chromosome, world)


#: How long closing the pool waits for a worker to exit before it kills it.
CLOSE_SECONDS = 10.0


class ProcessEvaluator:
    """A pool of long-lived worker processes; a dead or hung worker is replaced.

    In a multirun the pool outlives the job: the jobs of a sweep run one after another in
    the launcher's process, and each job's evaluator takes the pool of its size
    (:data:`_sweep_pools`), whose workers keep their pipelines, so a job pays neither the
    workers' start (spawn, pydrake import) nor, on a problem seen before, the build. Those
    pools end with the process; a single run's pool ends with the run.

    A chromosome whose worker died is retried once in a fresh pool, then marked
    failed; one that exceeds ``episode_timeout`` is marked failed at once.
    """

    def __init__(self, cfg: DictConfig) -> None:
        self.sections = pipeline_sections(cfg)
        self.key = pipeline_key(self.sections)
        self.workers = cfg.evaluator.workers or default_workers()
        self.timeout = float(cfg.evaluator.episode_timeout)
        self.context = multiprocessing.get_context(cfg.evaluator.start_method)
        self.pool_key = (self.workers, str(cfg.evaluator.start_method))
        self.shared = in_multirun()
        self.pool = _sweep_pools.get(self.pool_key) if self.shared else None
        if self.pool is None:
            self._new_pool()

    def _new_pool(self) -> None:
        self.pool = ProcessPoolExecutor(self.workers, mp_context=self.context)
        if self.shared:
            _sweep_pools[self.pool_key] = self.pool

    def _replace_pool(self) -> None:
        """Kill every worker (a hung one would never return) and start a fresh pool.

        ProcessPoolExecutor offers no public way to kill its workers, hence ``_processes``.
        """
        for process in list(getattr(self.pool, "_processes", {}).values()):
            process.kill()
        self.pool.shutdown(wait=False, cancel_futures=True)
        self._new_pool()

    def evaluate(
        self, chromosomes: np.ndarray, worlds: list[World] | None = None
    ) -> list[Evaluation]:
        self.worlds = worlds or [NOMINAL] * len(chromosomes)
        results: list[Evaluation | None] = [None] * len(chromosomes)
        suspects = self._run_batch(chromosomes, list(range(len(chromosomes))), results)
        # Retry each chromosome caught in a broken pool alone, so a deterministic
        # crasher is found and the innocent ones in its batch still get a result.
        for i in suspects:
            if self._run_batch(chromosomes, [i], results):
                results[i] = failed_evaluation("worker process died twice on this chromosome")
        return results  # type: ignore[return-value]

    def _run_batch(
        self, chromosomes: np.ndarray, indices: list[int], results: list[Evaluation | None]
    ) -> list[int]:
        """Evaluate ``indices`` into ``results``; return those lost to a broken pool."""
        futures: dict[int, Future] = {
            i: self.pool.submit(
                _evaluate_in_worker, self.key, self.sections, chromosomes[i], self.worlds[i]
            )
            for i in indices
        }
        lost: list[int] = []
        for i, future in futures.items():
            try:
                results[i] = future.result(timeout=self.timeout)
            except FutureTimeout:
                results[i] = failed_evaluation(f"episode exceeded {self.timeout:g} s wall clock")
                lost += [j for j in futures if results[j] is None and j != i]
                break
            except BrokenProcessPool:
                lost.append(i)
        if lost or any(results[j] is None for j in futures):
            self._replace_pool()
        return [j for j in lost if results[j] is None]

    def close(self) -> None:
        """Stop the workers, unless the pool serves the sweep's next job: kill any that has not
        exited within ``CLOSE_SECONDS``, since a worker killed while it held the pool's queue
        lock leaves its siblings waiting on that lock, and ``shutdown(wait=True)`` with them."""
        if self.shared:
            return
        processes = list(getattr(self.pool, "_processes", {}).values())
        self.pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.join(timeout=CLOSE_SECONDS)
            if process.is_alive():
                process.kill()
                process.join()


#: (workers, start method) -> the pool that the jobs of this process's multirun share.
_sweep_pools: dict[tuple[int, str], ProcessPoolExecutor] = {}


def in_multirun() -> bool:
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        return HydraConfig.get().mode == RunMode.MULTIRUN
    except (ImportError, ValueError):  # not inside a Hydra job
        return False


class _PipelineActor:
    """A Ray actor keeping its evaluation pipelines (Drake diagrams) for its lifetime."""

    def evaluate(
        self, key: str, sections: dict, chromosome: np.ndarray, world: World = NOMINAL
    ) -> Evaluation:
        return worker_pipeline(key, sections).evaluate(chromosome, world)


def ray_share(ray) -> int:
    """This job's share of the cluster's CPUs: all of them, divided by the jobs a joblib
    launcher runs at once, so that concurrent jobs each get actors instead of waiting for CPUs."""
    return max(1, int(ray.cluster_resources().get("CPU", 1)) // concurrent_jobs())


class RayEvaluator:
    """Long-lived Ray actors, one CPU each, fed through ``ray.util.ActorPool`` in order.

    Joins the cluster at ``evaluator.address`` or starts a local Ray with ``workers``
    CPUs; with ``workers: 0`` a job takes its share of the cluster (:func:`ray_share`). An
    actor that dies makes its chromosome a failed evaluation. In a multirun, Ray and
    the actors stay up for the sweep's next job, as the process evaluator's pool does.
    """

    def __init__(self, cfg: DictConfig) -> None:
        import ray

        self.ray = ray
        self.sections = pipeline_sections(cfg)
        self.key = pipeline_key(self.sections)
        self.shared = in_multirun()
        self.started_ray = not ray.is_initialized()
        if self.started_ray:
            local = {} if cfg.evaluator.address else {"num_cpus": cfg.evaluator.workers or None}
            ray.init(
                address=cfg.evaluator.address,
                include_dashboard=False,
                log_to_driver=False,
                **local,
            )
        self.workers = cfg.evaluator.workers or ray_share(ray)
        self.actors = _sweep_actors.get(self.workers) if self.shared else None
        if self.actors is None:
            self._new_actors()
        else:
            from ray.util import ActorPool

            self.pool = ActorPool(self.actors)

    def _new_actors(self) -> None:
        from ray.util import ActorPool

        actor = self.ray.remote(num_cpus=1)(_PipelineActor)
        self.actors = [actor.remote() for _ in range(self.workers)]
        self.pool = ActorPool(self.actors)
        if self.shared:
            _sweep_actors[self.workers] = self.actors

    def evaluate(
        self, chromosomes: np.ndarray, worlds: list[World] | None = None
    ) -> list[Evaluation]:
        from ray.exceptions import RayActorError

        results = []
        key, sections = self.key, self.sections
        worlds = worlds or [NOMINAL] * len(chromosomes)
        jobs = self.pool.map(
            lambda actor, task: actor.evaluate.remote(key, sections, *task),
            list(zip(chromosomes, worlds, strict=True)),
        )
        died = False
        while True:
            try:
                results.append(next(jobs))
            except StopIteration:
                break
            except RayActorError as error:
                died = True
                results.append(failed_evaluation(f"ray actor died: {error}".splitlines()[0]))
        if died:  # the next batch, and the sweep's next job, get a full set of live actors
            for actor in self.actors:
                self.ray.kill(actor)
            self._new_actors()
        return results

    def close(self) -> None:
        if self.shared:  # Ray shuts the actors down when the sweep's process exits
            return
        for actor in self.actors:
            self.ray.kill(actor)
        if self.started_ray:
            self.ray.shutdown()


#: Actor count -> the actors that the jobs of this process's multirun share.
_sweep_actors: dict[int, list] = {}


@hookimpl
def gaitbench_register_evaluators(register) -> None:
    register("serial", SerialEvaluator)
    register("process", ProcessEvaluator)
    register("ray", RayEvaluator)


@hookimpl
def gaitbench_register_configs(register) -> None:
    register("evaluator", "evaluator_schema", EvaluatorConfig)
