"""The run: config -> gait model -> evaluator -> optimiser, generation by generation.

``run(cfg)`` is the whole job, importable and testable; the Hydra entry point in
:mod:`gaitbench.cli` is a thin wrapper over it. The optimiser is driven by pymoo's
ask-and-tell interface so that gaitbench owns evaluation (parallel workers, the
duplicate cache, honest counting), tracking hooks and checkpoints.
"""

from __future__ import annotations

import inspect
import secrets
import time
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from pymoo.core.problem import Problem

from gaitbench import checkpoint as checkpoints
from gaitbench import finish, lineage, plugins, versions
from gaitbench.config import ConfigError, check_config, evaluation_budget, move_keys
from gaitbench.evaluation import combine
from gaitbench.genome import GeneLayout
from gaitbench.records import Evaluation, GenerationSummary, RunInfo, RunResult
from gaitbench.results.artifacts import RunFiles
from gaitbench.results.schema import CHECKPOINT
from gaitbench.results.store import StoreError, open_store
from gaitbench.world import (
    World,
    draw_worlds,
    world_section,
)


class RunFailed(RuntimeError):
    """Too many evaluations failed for the run's best to mean anything: the run ends FAILED."""


class GaitProblem(Problem):
    """Maximise fitness = minimise its negation, within the gene bounds.

    Populations are evaluated by gaitbench's evaluator (ask and tell), never by pymoo.
    """

    def __init__(self, layout: GeneLayout) -> None:
        super().__init__(n_var=layout.size, n_obj=1, xl=layout.lower, xu=layout.upper)

    def _evaluate(self, x, out, *args, **kwargs):
        raise RuntimeError("gaitbench evaluates populations itself (ask and tell)")


def distinct_share(chromosomes: np.ndarray) -> float:
    """Share of distinct genomes in a population (clones count once)."""
    chromosomes = np.asarray(chromosomes)
    if chromosomes.ndim != 2 or len(chromosomes) == 0:
        raise ValueError(f"distinct_share needs a non-empty 2-D array, got {chromosomes.shape}")
    return len(np.unique(chromosomes, axis=0)) / len(chromosomes)


def failure_verdict(evaluations: list[Evaluation], max_failed_share: float) -> str | None:
    """Why a run must end FAILED, or None: every evaluation failed, or more than
    ``max_failed_share`` of them did. Names the most common failure and its count."""
    failed = [e for e in evaluations if e.failed]
    if len(failed) == len(evaluations) > 0:
        why = "every one"
    elif len(failed) > max_failed_share * len(evaluations):
        why = f"more than max_failed_share={max_failed_share:g}"
    else:
        return None
    reason, count = Counter(e.failure or "no reason given" for e in failed).most_common(1)[0]
    return (
        f"run failed: {len(failed)} of {len(evaluations)} evaluations failed ({why}); "
        f"most common failure, {count} times: {reason}"
    )


@dataclass
class _Progress:
    """The run's mutable state; pickled whole into the checkpoint after every generation."""

    algorithm: Any
    cache: dict[bytes, Evaluation] = field(default_factory=dict)
    generations: list[GenerationSummary] = field(default_factory=list)
    evaluations: list[Evaluation] = field(default_factory=list)
    evaluations_requested: int = 0
    episodes_simulated: int = 0
    episode_wall_seconds: float = 0.0
    wall_seconds: float = 0.0
    best: tuple[float, np.ndarray, Evaluation] | None = None
    tracker_state: dict = field(default_factory=dict)
    #: None in a checkpoint written before lineage was recorded: that run goes on without.
    lineage: lineage.Lineage | None = None


def _write_checkpoint(path: Path, cfg: DictConfig, progress: _Progress) -> None:
    checkpoints.dump({"cfg": OmegaConf.to_container(cfg), "progress": progress}, path)


def load_checkpoint(path: Path) -> tuple[DictConfig, _Progress]:
    """The config and progress a checkpoint holds; a refused or broken file is a ConfigError."""
    try:
        saved = checkpoints.load(path)
        cfg = OmegaConf.create(saved["cfg"])
        move_keys(cfg)  # a checkpoint written before keys moved
        return cfg, saved["progress"]
    except checkpoints.CheckpointError as error:
        raise ConfigError(f"resume: {error}") from None
    except (KeyError, TypeError, AttributeError, EOFError, ImportError) as error:
        raise ConfigError(f"resume: checkpoint {path} cannot be loaded ({error})") from None


def resolve_resume(target: str, cfg: DictConfig, workdir: Path) -> tuple[Path, bool]:
    """A checkpoint path, or the run id of a tracked run, as ``(checkpoint, found_by_run_id)``.

    A run id is looked up in the run store of this command's tracker (``tracker.*``), which
    puts a checkpoint it has to download in ``workdir``.
    """
    path = Path(target)
    if path.is_dir():
        path = path / CHECKPOINT
    if path.is_file():
        return path, False
    try:
        found = open_store(cfg.tracker).find_checkpoint(target, workdir)
    except StoreError as error:  # the store is unreachable, say
        raise ConfigError(f"resume={target!r}: {error}") from None
    if found is not None and Path(found).is_file():
        return Path(found), True
    raise ConfigError(
        f"resume={target!r}: no checkpoint file of that name, and no run with that id and a "
        "checkpoint in the tracker's store (set tracker.tracking_uri=... to the store it ran in)"
    )


def output_dir_of(cfg: DictConfig) -> Path:
    if cfg.get("output_dir"):
        return Path(cfg.output_dir).expanduser().resolve()
    try:
        from hydra.core.hydra_config import HydraConfig

        return Path(HydraConfig.get().runtime.output_dir)
    except ValueError:  # not inside a Hydra app (tests, scripts)
        return (
            Path.cwd() / "outputs" / f"{time.strftime('%Y-%m-%d/%H-%M-%S')}-{secrets.token_hex(3)}"
        )


def _prepare_output_dir(path: Path) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as error:
        raise ConfigError(f"output_dir={str(path)!r} is not writable: {error.strerror}") from None


def build_optimizer(cfg: DictConfig, gait: Any) -> tuple[Any, np.ndarray]:
    """A new run's optimiser, set up, and generation 1, the shared initial population drawn
    from the problem's initial distribution (``gait.init``) with the run's seed, which the
    factory receives as ``initial``: its first ask."""
    seed = int(cfg.seed)
    factory = plugins.get("optimizer", cfg.optimizer.plugin)
    initial = gait.initial_population(int(cfg.optimizer.pop_size), np.random.default_rng(seed))
    # A factory that asks for ``sample`` draws from the problem's initial distribution; one
    # that asks for ``budget`` (a library that plans its search, e.g. Nevergrad) gets it.
    parameters = inspect.signature(factory).parameters
    extra: dict[str, Any] = {}
    if "sample" in parameters:
        extra["sample"] = gait.initial_population
    if "budget" in parameters:
        extra["budget"] = evaluation_budget(cfg)
    algorithm = factory(cfg.optimizer, gait.layout, initial, seed, **extra)
    algorithm.setup(GaitProblem(gait.layout), seed=seed, verbose=False)
    return algorithm, initial


def run(cfg: DictConfig, extra_plugins: list[object] = ()) -> RunResult:
    """Optimise a gait as ``cfg`` says; return the best individual and every generation.

    ``extra_plugins`` are objects with lifecycle hookimpls (e.g. a progress bar)
    registered for this run only, beside the configured tracker.
    """
    resumed = cfg.get("resume")
    progress: _Progress | None = None
    if resumed:
        checkpoint, by_run_id = resolve_resume(str(resumed), cfg, output_dir_of(cfg))
        saved, progress = load_checkpoint(checkpoint)
        if by_run_id:  # the run continues in the store it was found in
            saved.tracker = cfg.tracker
        cfg = saved
        output_dir = checkpoint.parent
    else:
        check_config(cfg)
        plugins.plugin_manager().hook.gaitbench_resolve_config(cfg=cfg)
        output_dir = output_dir_of(cfg)
        if (output_dir / CHECKPOINT).exists():
            raise ConfigError(
                f"output_dir={str(output_dir)!r} already holds a run's checkpoint: "
                f"continue it with resume={output_dir}, or choose another folder"
            )
    _prepare_output_dir(output_dir)

    seed = int(cfg.seed)
    try:
        gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    except (ValueError, OSError) as error:  # e.g. a reference chromosome file that is wrong
        raise ConfigError(f"gait: {error}") from None
    layout = gait.layout
    factory = plugins.get("optimizer", cfg.optimizer.plugin)
    info = RunInfo(
        cfg,
        layout,
        seed,
        output_dir,
        gait,
        resumed=bool(resumed),
        versions=versions.of_run(factory),
    )
    if progress is None:
        algorithm, _ = build_optimizer(cfg, gait)
        progress = _Progress(algorithm=algorithm, lineage=lineage.Lineage(layout))
    else:
        info.state.update(progress.tracker_state)
        info.evaluations = list(progress.evaluations)

    pm = plugins.plugin_manager()
    tracker = plugins.get("tracker", cfg.tracker.plugin)(cfg.tracker)
    run_objects = [RunFiles(), tracker, *extra_plugins]
    for obj in run_objects:
        pm.register(obj)
    status, result = "FAILED", None
    evaluator = None
    try:
        try:
            pm.hook.gaitbench_run_start(run=info)
        except ValueError as error:  # a tracker refusing the run: an unreachable store, say
            raise ConfigError(str(error)) from None
        progress.tracker_state = dict(info.state)
        evaluator = plugins.get("evaluator", cfg.evaluator.plugin)(cfg)
        result = _optimise(info, progress, evaluator, pm, output_dir / CHECKPOINT)
        verdict = failure_verdict(result.evaluations, float(cfg.get("max_failed_share", 0.5)))
        if verdict:
            result = None  # a FAILED run has no result (gaitbench_run_end's contract)
            raise RunFailed(verdict)
        result.finish = finish.run_steps(info, result, evaluator, lambda: _scored(progress))
        status = "FINISHED"
        return result
    except KeyboardInterrupt:
        status = "KILLED"
        raise
    finally:
        if evaluator is not None:
            evaluator.close()
        if progress.lineage is not None and len(progress.lineage):
            lineage.write(progress.lineage, progress.evaluations, output_dir)
        try:
            pm.hook.gaitbench_run_end(run=info, status=status, result=result)
        finally:
            for obj in run_objects:
                pm.unregister(obj)


def _scored(progress: _Progress) -> list[tuple[np.ndarray, Evaluation]]:
    """Every evaluation of the run with its genome (from the lineage's genome table); only
    the best's when a checkpoint from before lineage carries none."""
    if progress.lineage is None:
        _, best, evaluation = progress.best
        return [(best, evaluation)]
    genomes = [np.frombuffer(key, dtype=float) for key in progress.lineage.genomes]
    return [
        (genomes[number], evaluation)
        for number, evaluation in zip(progress.lineage.genome_of, progress.evaluations, strict=True)
    ]


def generation_worlds(cfg: DictConfig, generation: int) -> list[World]:
    """The K worlds every chromosome of ``generation`` is evaluated in (common random numbers)."""
    time_step = float(cfg.sim.get("time_step", 0.001))
    return draw_worlds(world_section(cfg), int(cfg.seed), generation, time_step)


def _evaluate_population(
    chromosomes: np.ndarray,
    generation: int,
    progress: _Progress,
    evaluator: Any,
    worlds: list[World],
    world_cfg: Any,
) -> list[Evaluation]:
    """Evaluate a population in ``worlds``, simulating only (genome, world) pairs never seen
    before in this run; the new ones of the whole generation go to the evaluator as one batch.

    The cache keys on the genome's bytes and the world's (empty for the nominal world), so a
    nominal run's keys are as they were before worlds existed.
    """
    keys = [x.tobytes() for x in chromosomes]
    new: dict[bytes, tuple[np.ndarray, World]] = {}
    for key, x in zip(keys, chromosomes, strict=True):
        for world in worlds:
            task = key + world.key()
            if task not in progress.cache and task not in new:
                new[task] = (x, world)
    if new:
        batch = np.array([x for x, _ in new.values()])
        tasks = [world for _, world in new.values()]
        # An evaluator is handed worlds only when one is not nominal (evaluate(chromosomes)
        # stays the whole interface of a nominal run).
        results = (
            evaluator.evaluate(batch)
            if all(world.nominal for world in tasks)
            else evaluator.evaluate(batch, tasks)
        )
        for task, evaluation in zip(new, results, strict=True):
            progress.cache[task] = evaluation
            progress.episode_wall_seconds += evaluation.wall_seconds
    progress.episodes_simulated += len(new)
    evaluations = []
    how, share = str(world_cfg.aggregate), float(world_cfg.cvar_share)
    for key in keys:
        tasks = [key + world.key() for world in worlds]
        first_time = any(task in new for task in tasks)
        for task in tasks:
            new.pop(task, None)
        evaluation = replace(
            combine([progress.cache[task] for task in tasks], how, share),
            generation=generation,
            chromosome_id=len(progress.evaluations) + len(evaluations),
            cached=not first_time,
        )
        evaluations.append(evaluation)
    return evaluations


def _reached(progress: _Progress, target: float | None) -> bool:
    """A fixed-target run is over once its best-so-far reaches the target."""
    return target is not None and progress.best is not None and progress.best[0] >= target


def _optimise(
    info: RunInfo, progress: _Progress, evaluator: Any, pm: Any, checkpoint: Path
) -> RunResult:
    cfg = info.cfg
    budget = evaluation_budget(cfg)
    target = cfg.budget.get("target")
    algorithm = progress.algorithm
    started = time.perf_counter() - progress.wall_seconds
    while progress.evaluations_requested < budget and not _reached(progress, target):
        population = algorithm.ask()
        if population is None or len(population) == 0:  # nothing new left to try
            break
        room = budget - progress.evaluations_requested
        population = population[:room]
        chromosomes = np.asarray(population.get("X"), dtype=float)
        generation = len(progress.generations) + 1
        first_id = len(progress.evaluations)
        # The ids travel with the individuals, so later children name their parents by them.
        population.set(lineage.ID_KEY, np.arange(first_id, first_id + len(population)))
        evaluations = _evaluate_population(
            chromosomes,
            generation,
            progress,
            evaluator,
            generation_worlds(cfg, generation),
            world_section(cfg),
        )
        for evaluation in evaluations:
            pm.hook.gaitbench_evaluation_end(run=info, evaluation=evaluation)
        fitness = np.array([e.fitness for e in evaluations])
        progress.evaluations += evaluations
        if progress.lineage is not None:
            progress.lineage.add(generation, population, chromosomes)
        progress.evaluations_requested += len(evaluations)
        best_index = int(np.argmax(fitness))
        if progress.best is None or fitness[best_index] > progress.best[0]:
            progress.best = (
                float(fitness[best_index]),
                chromosomes[best_index].copy(),
                evaluations[best_index],
            )
        population.set("F", -fitness[:, None])
        algorithm.tell(infills=population)
        if progress.lineage is not None:
            progress.lineage.survived(algorithm.pop.get(lineage.ID_KEY), generation)
        current = -np.asarray(algorithm.pop.get("F"), dtype=float)[:, 0]
        progress.wall_seconds = time.perf_counter() - started
        summary = GenerationSummary(
            generation=generation,
            fitness=current,
            best_fitness=progress.best[0],
            best_chromosome=progress.best[1],
            best_evaluation=progress.best[2],
            evaluations_requested=progress.evaluations_requested,
            episodes_simulated=progress.episodes_simulated,
            wall_seconds=progress.wall_seconds,
            episode_wall_seconds=progress.episode_wall_seconds,
            distinct_share=distinct_share(np.asarray(algorithm.pop.get("X"))),
            failures=sum(e.failed for e in evaluations),
            worlds_survived=float(np.mean([e.worlds_survived for e in evaluations])),
        )
        progress.generations.append(summary)
        pm.hook.gaitbench_generation_end(run=info, generation=summary)
        progress.tracker_state = dict(info.state)
        _write_checkpoint(checkpoint, cfg, progress)
    best_fitness, best_chromosome, best_evaluation = progress.best
    return RunResult(
        best_fitness=best_fitness,
        best_chromosome=best_chromosome,
        best_evaluation=best_evaluation,
        generations=progress.generations,
        evaluations=progress.evaluations,
        evaluations_requested=progress.evaluations_requested,
        episodes_simulated=progress.episodes_simulated,
        wall_seconds=progress.wall_seconds,
        episode_wall_seconds=progress.episode_wall_seconds,
        output_dir=checkpoint.parent,
    )
