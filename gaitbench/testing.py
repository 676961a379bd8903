"""Contract checks for plugin authors: ``check_optimizer``, ``check_fitness``,
``check_simulator`` and ``check_gait_model``.

Each drives the plugin the way the core does, without an engine where it can (an analytic
stub problem stands in for the robot), and raises :class:`ContractError` naming the rule that
broke. Call them from your plugin's tests; ``python -m gaitbench plugins --check`` runs them
on every installed plugin. The rules are those of :mod:`gaitbench.api`.
"""

from __future__ import annotations

import dataclasses
import inspect
import pickle
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gaitbench.api import (
    Episode,
    FitnessFunction,
    FloatArray,
    GaitModel,
    GaitModelFactory,
    GeneLayout,
    JointTrajectory,
    NotResumable,
    OptimizerFactory,
    Simulator,
    SimulatorFactory,
)
from gaitbench.hookspecs import hookimpl
from gaitbench.robot import LEG_JOINTS

__all__ = [
    "ContractError",
    "InterruptAfter",
    "OptimizerReport",
    "StubSimulator",
    "check_fitness",
    "check_gait_model",
    "check_optimizer",
    "check_simulator",
    "processes_with",
    "stub_config",
    "stub_fitness",
    "stub_layout",
    "stub_run",
]

TERMINATIONS = ("goal", "timeout", "fell", "failed")


class ContractError(AssertionError):
    """A plugin broke a rule of its kind's contract; the message names the rule."""

    def __init__(self, kind: str, rule: str, detail: str) -> None:
        super().__init__(f"{kind} contract, rule {rule!r}: {detail}")
        self.kind, self.rule = kind, rule


def _require(ok: bool, kind: str, rule: str, detail: str) -> None:
    if not ok:
        raise ContractError(kind, rule, detail)


def as_config(cfg: Any) -> DictConfig:
    """A DictConfig from a DictConfig, a dict, or a schema dataclass (class or instance)."""
    if isinstance(cfg, DictConfig):
        return cfg
    node = OmegaConf.structured(cfg) if dataclasses.is_dataclass(cfg) else OmegaConf.create(cfg)
    return cast(DictConfig, node)


# --- the analytic stub problem -----------------------------------------------------------------


def stub_layout(n_genes: int = 8) -> GeneLayout:
    """Genes of every kind and both planes, with unequal, asymmetric bounds (so that a wrapper
    that ignores the bounds, or normalises them wrongly, is caught)."""
    i = np.arange(n_genes, dtype=float)
    return GeneLayout(
        names=tuple(f"g{k}" for k in range(n_genes)),
        planes=tuple("sagittal" if k % 2 == 0 else "frontal" for k in range(n_genes)),
        kinds=tuple(("poly", "A", "B", "C")[k % 4] for k in range(n_genes)),
        lower=-1.0 - 0.5 * i,
        upper=0.5 + 0.25 * i,
    )


def stub_fitness(layout: GeneLayout, chromosomes: FloatArray) -> FloatArray:
    """A smooth hill in (0, 1], peaking inside the box off its centre: fitness to maximise."""
    width = layout.upper - layout.lower
    peak = layout.lower + 0.3 * width
    z = (np.asarray(chromosomes, dtype=float) - peak) / width
    return np.asarray(1.0 / (1.0 + 10.0 * np.sum(z * z, axis=1)), dtype=np.float64)


# --- optimisers ------------------------------------------------------------------------------


@dataclass
class OptimizerReport:
    """What :func:`check_optimizer` saw."""

    generations: int
    evaluations: int
    best_fitness: float
    initial_best_fitness: float
    #: None if the algorithm resumed bit-identically, else the :class:`NotResumable` message.
    not_resumable: str | None


def _initial_population(layout: GeneLayout, pop_size: int, seed: int) -> FloatArray:
    rng = np.random.default_rng(seed)
    return np.asarray(rng.uniform(layout.lower, layout.upper, (pop_size, layout.size)))


@dataclass
class UniformSample:
    """``sample(n, rng)`` for the stub problem: uniform in the box (picklable, as the real one)."""

    layout: GeneLayout

    def __call__(self, n: int, rng: np.random.Generator) -> FloatArray:
        return np.asarray(rng.uniform(self.layout.lower, self.layout.upper, (n, self.layout.size)))


def _build(
    factory: OptimizerFactory, cfg: DictConfig, layout: GeneLayout, seed: int, budget: int
) -> Any:
    from pymoo.core.algorithm import Algorithm
    from pymoo.core.termination import NoTermination

    from gaitbench.run import GaitProblem

    initial = _initial_population(layout, int(cfg.pop_size), seed)
    parameters = inspect.signature(factory).parameters
    extra: dict[str, Any] = {}
    if "sample" in parameters:
        extra["sample"] = UniformSample(layout)
    if "budget" in parameters:
        extra["budget"] = budget
    algorithm = factory(cfg, layout, initial.copy(), seed, **extra)
    kind = "optimizer"
    _require(
        isinstance(algorithm, Algorithm),
        kind,
        "returns-algorithm",
        f"the factory returned {type(algorithm).__name__}, not a pymoo Algorithm",
    )
    _require(
        isinstance(algorithm.termination, NoTermination),
        kind,
        "no-termination",
        f"termination is {type(algorithm.termination).__name__}; build it with "
        "termination=NoTermination() (the core owns the budget)",
    )
    algorithm.setup(GaitProblem(layout), seed=seed, verbose=False)
    return algorithm, initial


def _step(
    algorithm: Any, layout: GeneLayout, pop_size: int, generation: int, room: int, initial: Any
) -> tuple[FloatArray, FloatArray] | None:
    """One ask and tell as the core does; None if the algorithm has nothing left to ask."""
    kind = "optimizer"
    population = algorithm.ask()
    if population is None or len(population) == 0:
        _require(generation > 1, kind, "first-ask", "the first ask() returned nothing")
        return None
    asked = len(population)
    population = population[:room]
    X = population.get("X")
    _require(
        isinstance(X, np.ndarray) and X.ndim == 2 and X.shape[1] == layout.size,
        kind,
        "ask-shape",
        f"ask() #{generation} returned X of shape {np.shape(X)}; need (n, {layout.size})",
    )
    X = np.asarray(X, dtype=float)
    if generation == 1:
        _require(
            X.shape == initial.shape and X.tobytes() == initial.tobytes(),
            kind,
            "first-ask",
            "the first ask() must return exactly the initial population "
            f"({initial.shape[0]} rows, same values, same order)",
        )
    else:
        _require(
            len(X) == min(pop_size, room),
            kind,
            "ask-size",
            f"ask() #{generation} returned {len(X)} individuals; optimizer.pop_size is {pop_size}",
        )
    _require(bool(np.isfinite(X).all()), kind, "ask-bounds", f"ask() #{generation}: non-finite")
    outside = (X < layout.lower) | (X > layout.upper)
    _require(
        not outside.any(),
        kind,
        "ask-bounds",
        f"ask() #{generation} is outside the bounds of gene "
        f"{layout.names[int(np.flatnonzero(outside.any(axis=0))[0])] if outside.any() else ''}",
    )
    fitness = stub_fitness(layout, X)
    population.set("F", -fitness[:, None])
    if len(X) == asked:
        algorithm.tell(infills=population)
        return X, fitness
    try:
        algorithm.tell(infills=population)
    except Exception as error:  # noqa: BLE001 - any error here is this rule broken
        raise ContractError(
            kind,
            "cut-generation",
            f"tell() of the last generation cut to fit the budget ({len(X)} of the {asked} "
            f"asked) raised {type(error).__name__}: {error}",
        ) from error
    return X, fitness


def _check_pop(algorithm: Any, layout: GeneLayout, told: set[float], generation: int) -> None:
    kind = "optimizer"
    pop = algorithm.pop
    _require(
        pop is not None and len(pop) > 0,
        kind,
        "pop",
        f"after tell #{generation}, algorithm.pop is empty",
    )
    X, F = np.asarray(pop.get("X"), dtype=float), pop.get("F")
    _require(
        F is not None and np.shape(F) == (len(pop), 1) and X.shape == (len(pop), layout.size),
        kind,
        "pop",
        f"after tell #{generation}, algorithm.pop has X {X.shape} and F {np.shape(F)}; need "
        f"(n, {layout.size}) and (n, 1)",
    )
    unknown = [f for f in np.asarray(F, dtype=float)[:, 0] if float(f) not in told]
    _require(
        not unknown,
        kind,
        "pop",
        f"after tell #{generation}, algorithm.pop holds F={unknown[:3]} that the core never told "
        "(pop must hold evaluated individuals: it feeds the generation's max/mean/min fitness)",
    )


def _drive(
    algorithm: Any, layout: GeneLayout, pop_size: int, budget: int, initial: Any, start: int = 0
) -> tuple[list[FloatArray], list[FloatArray]]:
    asked: list[FloatArray] = []
    fitness: list[FloatArray] = []
    told: set[float] = set()
    spent = start
    generation = start // pop_size if start else 0
    while spent < budget:
        generation += 1
        step = _step(algorithm, layout, pop_size, generation, budget - spent, initial)
        if step is None:
            break
        asked.append(step[0])
        fitness.append(step[1])
        told.update(float(-f) for f in step[1])
        spent += len(step[0])
        if start == 0:  # a resumed copy cannot know what was told before the snapshot
            _check_pop(algorithm, layout, told, generation)
    return asked, fitness


def check_optimizer(
    factory: OptimizerFactory,
    cfg: Any,
    *,
    layout: GeneLayout | None = None,
    generations: int = 6,
    seed: int = 3,
) -> OptimizerReport:
    """Run the optimiser contract on the stub problem; raise :class:`ContractError` if broken.

    ``cfg`` is the ``optimizer`` section (a DictConfig, dict or schema dataclass). The budget
    is ``generations x pop_size`` less half a generation, so the last tell is cut short as the
    core cuts it. Checked: the config keys, ``NoTermination``, the first ask, ask sizes and
    bounds, ``algorithm.pop``, pickling and a bit-identical resume from generation 2 (or a
    :class:`NotResumable` refusal), and the same run again under the same seed.
    """
    kind = "optimizer"
    cfg = as_config(cfg)
    for key in ("plugin", "name", "pop_size"):
        _require(key in cfg, kind, "config", f"the optimizer section has no {key!r} key")
    pop_size = cfg.pop_size
    _require(isinstance(pop_size, int) and pop_size >= 1, kind, "config", f"pop_size={pop_size!r}")
    layout = layout or stub_layout()
    budget = max(pop_size * generations - pop_size // 2, pop_size + 1)

    algorithm, initial = _build(factory, cfg, layout, seed, budget)
    snapshot_at = min(2, generations - 1)
    asked, fitness = _drive(algorithm, layout, pop_size, snapshot_at * pop_size, initial)
    try:
        snapshot = pickle.dumps(algorithm)
    except Exception as error:  # noqa: BLE001 - any failure to pickle breaks checkpoints
        raise ContractError(kind, "pickle", f"the algorithm does not pickle: {error}") from None
    done = sum(len(x) for x in asked)
    more_asked, more_fitness = _drive(algorithm, layout, pop_size, budget, initial, start=done)
    asked += more_asked
    fitness += more_fitness

    not_resumable = None
    try:
        copy = pickle.loads(snapshot)
    except NotResumable as error:
        not_resumable = str(error)
    if not_resumable is None:
        resumed, _ = _drive(copy, layout, pop_size, budget, initial, start=done)
        _require(
            len(resumed) == len(more_asked)
            and all(a.tobytes() == b.tobytes() for a, b in zip(resumed, more_asked, strict=True)),
            kind,
            "resume",
            "unpickled after generation 2, the algorithm asks for different individuals than "
            "the original did: keep every random generator and library state in the pickle, "
            "or raise gaitbench.api.NotResumable from __setstate__",
        )

    rerun = _build(factory, cfg, layout, seed, budget)[0]
    again, _ = _drive(rerun, layout, pop_size, budget, initial)
    _require(
        len(again) == len(asked)
        and all(a.tobytes() == b.tobytes() for a, b in zip(again, asked, strict=True)),
        kind,
        "determinism",
        f"two runs with seed={seed} asked for different individuals: draw all randomness from "
        "the seed (not the global numpy or Python random state, not the clock)",
    )
    all_fitness = np.concatenate(fitness)
    return OptimizerReport(
        generations=len(asked),
        evaluations=int(all_fitness.size),
        best_fitness=float(all_fitness.max()),
        initial_best_fitness=float(fitness[0].max()),
        not_resumable=not_resumable,
    )


# --- fitness functions -------------------------------------------------------------------------


def _episode(distances: Sequence[float], termination: str, seconds: float, drift: float) -> Episode:
    """A plausible episode: the base at x = distances[i] after each 0.96 s cycle."""
    times = np.arange(len(distances)) * 0.96
    if termination in ("goal", "fell") and len(times) > 1:
        times[-1] -= 0.3  # ended mid-cycle
    x = np.asarray(distances, dtype=float)
    y = np.linspace(0.0, drift, len(x))
    t = np.linspace(0.0, float(times[-1]), 2 * len(x))
    return Episode(
        interval_xy=np.column_stack([x, y]),
        interval_times=times,
        base_path=np.column_stack(
            [t, np.interp(t, times, x), np.interp(t, times, y), np.full_like(t, 0.3)]
        ),
        termination=termination,
        sim_seconds=float(times[-1]) if termination != "timeout" else seconds,
        wall_seconds=0.1,
        fall_time=float(times[-1]) if termination == "fell" else None,
        goal_time=float(times[-1]) if termination == "goal" else None,
        cycle_seconds=0.96,
    )


def sample_episodes() -> list[Episode]:
    """Walks to the goal, times out, falls mid-cycle, stands still, walks backward, drifts."""
    return [
        _episode([0.0, 0.4, 0.9, 1.4, 1.7], "goal", 15.0, 0.05),
        _episode([0.0, 0.2, 0.35, 0.5], "timeout", 2.88, -0.1),
        _episode([0.0, 0.3, 0.45], "fell", 15.0, 0.2),
        _episode([0.0, 0.0], "timeout", 0.96, 0.0),
        _episode([0.0, -0.2, -0.5], "timeout", 1.92, 0.0),
        _episode([0.0, 0.1, 0.2, 0.3], "timeout", 2.88, 0.6),
        _episode([0.0], "fell", 15.0, 0.0),
    ]


class _FixedGait:
    """A gait model whose trajectory is irrelevant: the simulator below ignores it."""

    layout = stub_layout(2)

    def trajectory(self, chromosome: FloatArray, seconds: float) -> JointTrajectory:
        times = np.array([0.0, seconds])
        zeros = np.zeros((2, len(LEG_JOINTS)))
        return JointTrajectory(times, zeros, zeros, cycle_seconds=0.96)


class _ReplaySimulator:
    """Hands back a given episode, so the core's scoring runs on it."""

    def __init__(self, episode: Episode) -> None:
        self.episode = episode

    def run_episode(self, trajectory: JointTrajectory) -> Episode:
        return self.episode


def _score(function: FitnessFunction, cfg: DictConfig, episode: Episode) -> Any:
    """The core's own scoring (:class:`gaitbench.evaluation.EvaluationPipeline`) of one episode."""
    from gaitbench.evaluation import EvaluationPipeline

    pipeline = EvaluationPipeline.__new__(EvaluationPipeline)
    pipeline.gait = _FixedGait()
    pipeline.simulator = _ReplaySimulator(episode)
    pipeline.fitness_function = function
    pipeline.fitness_cfg = cfg
    pipeline.episode_seconds = 15.0
    return pipeline.evaluate(np.zeros(2))


def check_fitness(
    function: FitnessFunction, cfg: Any, episodes: Sequence[Episode] | None = None
) -> list[float]:
    """Run the fitness contract on ``episodes`` (default: :func:`sample_episodes`) and on failed
    episodes; return the fitness of each of ``episodes``.

    Checked: a finite real number, the same twice, the episode left unchanged, the core's
    pipeline scoring it as the function does; and on a failed episode, that the core gives 0
    without calling the function (so a fitness need not handle empty arrays).
    """
    kind = "fitness"
    cfg = as_config(cfg)
    _require("plugin" in cfg, kind, "config", "the fitness section has no 'plugin' key")
    values = []
    for index, episode in enumerate(episodes or sample_episodes()):
        before = pickle.dumps(episode)
        value = function(episode, cfg)
        where = f"on episode #{index} ({episode.termination}, {episode.distance:.2f} m)"
        _require(
            isinstance(value, int | float | np.floating) and not isinstance(value, bool),
            kind,
            "returns-float",
            f"{where} it returned {type(value).__name__}, not a number",
        )
        _require(bool(np.isfinite(value)), kind, "finite", f"{where} it returned {value}")
        _require(pickle.dumps(episode) == before, kind, "no-side-effects", f"{where} it changed it")
        _require(
            function(episode, cfg) == value,
            kind,
            "deterministic",
            f"{where} it returned two values",
        )
        scored = _score(function, cfg, episode)
        _require(
            scored.fitness == float(value) and not scored.failed,
            kind,
            "pipeline",
            f"{where} the core scored {scored.fitness} ({scored.termination}), "
            f"the function {value}",
        )
        values.append(float(value))
    calls: list[Episode] = []

    def counting(episode: Episode, cfg: DictConfig) -> float:
        calls.append(episode)
        return float(function(episode, cfg))

    for reason in ("SolverError: contact", "episode exceeded 300 s wall clock"):
        scored = _score(counting, cfg, Episode.not_simulated(reason))
        _require(
            scored.fitness == 0.0 and scored.failed and not calls,
            kind,
            "failed-episodes",
            "a failed episode must score 0 without calling the fitness function",
        )
    return values


# --- simulators and gait models ----------------------------------------------------------------


def standing_trajectory(seconds: float, cycle_seconds: float = 0.96) -> JointTrajectory:
    """Every leg joint held at 0 for ``seconds``: a trajectory any biped simulator can run."""
    times = np.arange(0.0, seconds + 1e-9, 0.01)
    zeros = np.zeros((times.size, len(LEG_JOINTS)))
    return JointTrajectory(times, zeros, zeros.copy(), cycle_seconds=cycle_seconds)


def _check_episode(returned: Any, max_seconds: float, where: str) -> Episode:
    kind = "simulator"
    _require(
        isinstance(returned, Episode),
        kind,
        "returns-episode",
        f"{where}: run_episode returned {type(returned).__name__}, not gaitbench.api.Episode",
    )
    episode: Episode = returned
    _require(
        episode.termination in TERMINATIONS,
        kind,
        "termination",
        f"{where}: termination {episode.termination!r}; allowed: {', '.join(TERMINATIONS)}",
    )
    if episode.termination == "failed":
        return episode
    xy, times, path = episode.interval_xy, episode.interval_times, episode.base_path
    _require(
        xy.ndim == 2 and xy.shape[1] == 2 and times.shape == (len(xy),) and len(xy) >= 1,
        kind,
        "interval-shape",
        f"{where}: interval_xy {xy.shape} and interval_times {times.shape}; need (k, 2), (k,)",
    )
    _require(
        path.ndim == 2 and path.shape[1] == 4 and len(path) >= 2,
        kind,
        "path-shape",
        f"{where}: base_path has shape {path.shape}; need (m >= 2, 4) rows of (t, x, y, z)",
    )
    finite = all(np.isfinite(a).all() for a in (xy, times, path))
    _require(finite, kind, "finite", f"{where}: non-finite positions or times")
    _require(
        times[0] == 0.0 and bool(np.all(np.diff(times) > 0)) and path[0, 0] == 0.0,
        kind,
        "times",
        f"{where}: interval_times and base_path's t must start at 0 and increase",
    )
    slack = 0.05 * max_seconds + 0.05
    _require(
        0 < episode.sim_seconds <= max_seconds + slack and times[-1] <= max_seconds + slack,
        kind,
        "max-seconds",
        f"{where}: sim_seconds={episode.sim_seconds:g} with sim.max_seconds={max_seconds:g}",
    )
    _require(
        (episode.termination != "fell" or episode.fall_time is not None)
        and (episode.termination != "goal" or episode.goal_time is not None),
        kind,
        "event-times",
        f"{where}: a {episode.termination!r} episode needs its fall_time / goal_time",
    )
    return episode


def check_simulator(
    factory: SimulatorFactory, cfg: Any, trajectory: JointTrajectory | None = None
) -> Episode:
    """Run the simulator contract; return the first episode.

    ``cfg`` is the ``sim`` section (its ``max_seconds`` sets the episode length: keep it short).
    Checked: the protocol, the episode's fields, the time limit, and that a second episode of
    the same trajectory from the same simulator is identical (each episode starts from a reset).
    """
    kind = "simulator"
    cfg = as_config(cfg)
    _require("max_seconds" in cfg, kind, "config", "the sim section has no 'max_seconds' key")
    max_seconds = float(cfg.max_seconds)
    simulator = factory(cfg)
    _require(
        isinstance(simulator, Simulator),
        kind,
        "protocol",
        f"{type(simulator).__name__} has no run_episode(trajectory)",
    )
    trajectory = trajectory or standing_trajectory(max_seconds)
    first = _check_episode(simulator.run_episode(trajectory), max_seconds, "episode 1")
    second = _check_episode(simulator.run_episode(trajectory), max_seconds, "episode 2")
    same = first.termination == second.termination and all(
        np.array_equal(a, b)
        for a, b in (
            (first.interval_xy, second.interval_xy),
            (first.interval_times, second.interval_times),
            (first.base_path, second.base_path),
        )
    )
    _require(
        same,
        kind,
        "reset",
        "the same trajectory simulated twice gave two episodes: reset the whole state (and any "
        "random generator) at the start of every episode",
    )
    return first


def check_gait_model(factory: GaitModelFactory, cfg: Any, seconds: float = 2.0) -> GaitModel:
    """Run the gait model contract; return the model.

    Checked: the layout, the reference and initial population (shape, dtype, bounds, drawn from
    the given generator only), and the trajectory (shape, finite, from 0 to ``seconds``, the
    same twice).
    """
    kind = "gait model"
    model = factory(as_config(cfg))
    _require(isinstance(model, GaitModel), kind, "protocol", f"{type(model).__name__}: no layout")
    layout = model.layout
    _require(isinstance(layout, GeneLayout), kind, "layout", "layout is not a GeneLayout")

    def within(x: FloatArray, what: str) -> None:
        ok = bool(np.all((x >= layout.lower) & (x <= layout.upper)) and np.isfinite(x).all())
        _require(ok, kind, "bounds", f"{what} is outside the gene bounds or non-finite")

    reference = np.asarray(model.reference())
    _require(reference.shape == (layout.size,), kind, "reference", f"shape {reference.shape}")
    within(reference, "reference()")
    population = model.initial_population(5, np.random.default_rng(7))
    _require(
        isinstance(population, np.ndarray)
        and population.dtype == np.float64
        and population.shape == (5, layout.size),
        kind,
        "initial-population",
        f"initial_population(5, rng) gave {type(population).__name__} "
        f"{getattr(population, 'dtype', '')} {np.shape(population)}; "
        f"need float64 (5, {layout.size})",
    )
    within(population, "initial_population()")
    np.random.seed(12345)  # a model that draws from the global state would now differ
    again = model.initial_population(5, np.random.default_rng(7))
    _require(
        np.array_equal(population, again),
        kind,
        "initial-population",
        "initial_population(n, rng) must draw from rng only (two calls with equal rngs differed)",
    )
    trajectory = model.trajectory(reference, seconds)
    _require(
        isinstance(trajectory, JointTrajectory),
        kind,
        "trajectory",
        f"trajectory() returned {type(trajectory).__name__}, not a JointTrajectory",
    )
    times = trajectory.times
    _require(
        times[0] == 0.0 and times[-1] >= seconds - 0.05 and bool(np.all(np.diff(times) > 0)),
        kind,
        "trajectory",
        f"knot times run from {times[0]:g} to {times[-1]:g}; need 0 to about {seconds:g}",
    )
    _require(
        bool(np.isfinite(trajectory.positions).all() and np.isfinite(trajectory.velocities).all())
        and trajectory.cycle_seconds > 0,
        kind,
        "trajectory",
        "non-finite positions or velocities, or cycle_seconds <= 0",
    )
    repeat = model.trajectory(reference, seconds)
    _require(
        np.array_equal(repeat.positions, trajectory.positions),
        kind,
        "trajectory",
        "the same chromosome gave two trajectories",
    )
    return model


# --- the real run loop on a stub simulator -----------------------------------------------------


class StubSimulator:
    """Walks as far as the commanded left hip pitch is high, in no time: the whole run loop
    (evaluator, cache, budget, checkpoints, tracker) without an engine."""

    def __init__(self, sim_cfg: DictConfig) -> None:
        self.seconds = float(sim_cfg.max_seconds)

    def run_episode(self, trajectory: JointTrajectory) -> Episode:
        distance = float(np.tanh(trajectory.positions[:, 2].mean() * 4) + 1.0)
        return Episode(
            interval_xy=np.array([[0.0, 0.0], [distance, 0.0]]),
            interval_times=np.array([0.0, self.seconds]),
            base_path=np.array([[0.0, 0.0, 0.0, 0.3], [self.seconds, distance, 0.0, 0.3]]),
            termination="timeout",
            sim_seconds=self.seconds,
            wall_seconds=0.0,
        )


def stub_distance(episode: Episode, cfg: DictConfig) -> float:
    """The stub's fitness: forward distance."""
    return episode.distance


def stub_config(folder: Any, overrides: Sequence[str] = ()) -> DictConfig:
    """The composed config with ``overrides``, on the stub simulator (``sim.plugin=kit_stub``)
    and fitness, a serial evaluator, and MLflow and checkpoints in ``folder``."""
    from gaitbench import plugins
    from gaitbench.config import compose

    registry = plugins.registry()
    for kind, name, obj in (
        ("simulator", "kit_stub", StubSimulator),
        ("fitness", "kit_stub_distance", stub_distance),
    ):
        if name not in registry.entries[kind]:
            registry.register(kind, name, obj, "gaitbench.testing")
    cfg = compose(
        ["evaluator=serial", f"tracker.tracking_uri=sqlite:///{folder}/mlflow.db", *overrides]
    )
    cfg.sim = OmegaConf.create({"plugin": "kit_stub", "max_seconds": 2.0})
    cfg.fitness = OmegaConf.create({"plugin": "kit_stub_distance"})
    cfg.output_dir = f"{folder}/run"
    return cfg


def stub_run(
    folder: Any, overrides: Sequence[str] = (), extra_plugins: Sequence[object] = ()
) -> Any:
    """:func:`gaitbench.run.run` of :func:`stub_config`: returns the RunResult."""
    from gaitbench.run import run

    return run(stub_config(folder, overrides), extra_plugins=list(extra_plugins))


class InterruptAfter:
    """Interrupts a run after generation ``generation``, as Ctrl-C would (to test resume)."""

    def __init__(self, generation: int) -> None:
        self.generation = generation

    @hookimpl(trylast=True)
    def gaitbench_generation_end(self, run: Any, generation: Any) -> None:
        if generation.generation == self.generation:
            raise KeyboardInterrupt


#: ``plugins --check`` runs the check of a registered kind with (factory-or-function, section).
CHECKS: dict[str, Callable[..., Any]] = {
    "optimizer": check_optimizer,
    "fitness": check_fitness,
    "simulator": check_simulator,
    "gait_model": check_gait_model,
}


def processes_with(marker: str) -> list[int]:
    """Live processes whose environment holds ``marker`` (Linux ``/proc``): a command started
    with the marker in its environment and everything it started, to check none outlives it."""
    found = []
    for environ in Path("/proc").glob("[0-9]*/environ"):
        try:
            if marker.encode() in environ.read_bytes():
                found.append(int(environ.parent.name))
        except OSError:  # gone meanwhile, or not ours to read
            continue
    return found
