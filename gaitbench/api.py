"""The public interface a gaitbench plugin is written against: one module to import from.

It holds a :class:`typing.Protocol` per plugin kind (what each registered factory builds), the
records they exchange (:class:`Episode`, :class:`JointTrajectory`, :class:`GeneLayout`,
:class:`Evaluation` and the run records trackers see), and base config dataclasses that every
option of a group must extend (the keys the core itself reads). ``docs/plugins.md`` explains
the contracts; :mod:`gaitbench.testing` checks them.

A simulator of the built-in robot subclasses :class:`Engine` (the shared episode: supervisor,
stops, trajectory checks), its config extends :class:`SharedSimConfig` (a
:class:`SimulatorConfig`), and its hooks call :func:`check_simulator_config` and
:func:`upgrade_simulator_config` (docs/architecture.md, "Adding an engine").

This module is imported while plugins load (before ``--help``), so it stays light: pymoo's
``Algorithm`` is imported only when first used.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, TypeAlias, runtime_checkable

import numpy as np
import numpy.typing as npt
from omegaconf import MISSING, DictConfig

from gaitbench.checkpoint import CheckpointError
from gaitbench.checks import ranged
from gaitbench.genome import GeneLayout
from gaitbench.hookspecs import TrackerUnavailable, hookimpl
from gaitbench.records import Episode, Evaluation, GenerationSummary, RunInfo, RunResult
from gaitbench.robot import LEG_JOINTS
from gaitbench.simulation import (
    Engine,
    RobotState,
    SharedSimConfig,
    SimulatorConfig,
    check_choices,
    check_positive,
    check_shared_sim_config,
    check_simulator_config,
    check_time_step,
    stand_on_soles,
    upgrade_simulator_config,
)
from gaitbench.trajectory import JointTrajectory
from gaitbench.world import World

if TYPE_CHECKING:
    from pymoo.core.algorithm import Algorithm


__all__ = [
    "LEG_JOINTS",
    "Algorithm",
    "ConfigRegister",
    "Engine",
    "Episode",
    "Evaluation",
    "Evaluator",
    "EvaluatorConfig",
    "EvaluatorFactory",
    "FitnessConfig",
    "FitnessFunction",
    "FloatArray",
    "GaitModel",
    "GaitModelConfig",
    "GaitModelFactory",
    "GeneLayout",
    "GenerationSummary",
    "JointTrajectory",
    "NotResumable",
    "OptimizerConfig",
    "OptimizerFactory",
    "Register",
    "RunInfo",
    "RobotState",
    "RunResult",
    "SamplingOptimizerFactory",
    "SharedSimConfig",
    "Simulator",
    "SimulatorConfig",
    "SimulatorFactory",
    "Tracker",
    "TrackerConfig",
    "TrackerFactory",
    "TrackerUnavailable",
    "World",
    "check_choices",
    "check_positive",
    "check_shared_sim_config",
    "check_simulator_config",
    "check_time_step",
    "hookimpl",
    "stand_on_soles",
    "upgrade_simulator_config",
]

#: Chromosomes and populations: float64, one row per individual, one column per gene.
FloatArray: TypeAlias = npt.NDArray[np.float64]


# --- base config dataclasses: the keys the core reads from every option of a group -----------


@dataclass
class GaitModelConfig:
    """Base of every ``gait=`` option."""

    plugin: str = MISSING


@dataclass
class FitnessConfig:
    """Base of every ``fitness=`` option; the whole section is the fitness function's ``cfg``."""

    plugin: str = MISSING


@dataclass
class OptimizerConfig:
    """Base of every ``optimizer=`` option.

    ``plugin`` picks the registered factory (which code runs); ``name`` is only a label (MLflow
    tag ``optimizer``, report rows), so two options may share a plugin with different settings
    (``ga1`` .. ``ga4`` are all ``plugin: genetic``). The option's own name (``optimizer=ga4``)
    is the file or ConfigStore entry that fills this section.
    """

    plugin: str = MISSING
    name: str = MISSING
    #: Individuals per generation: the initial population's rows and every later ``ask()``.
    pop_size: int = ranged(20, ge=1)
    #: Shorthand for ``budget.evaluations = pop_size x generations``; null: the budget decides.
    generations: int | None = None


@dataclass
class EvaluatorConfig:
    """Base of every ``evaluator=`` option (its factory receives the whole run config)."""

    plugin: str = MISSING


@dataclass
class TrackerConfig:
    """Base of every ``tracker=`` option. Which pictures a run draws is ``finish.*``: the end
    stage (:mod:`gaitbench.finish`) draws them, whatever the tracker, and a tracker sends them."""

    plugin: str = MISSING


# --- what the registered factories build --------------------------------------------------------


@runtime_checkable
class Simulator(Protocol):
    """Runs one episode per call, from a fresh reset, in the calling process."""

    def run_episode(self, trajectory: JointTrajectory) -> Episode:
        """Simulate ``trajectory`` until the goal, the time limit or a fall.

        Return :meth:`Episode.not_simulated` (or raise: the pipeline records it) for a
        trajectory that cannot be simulated. ``base_path`` columns are (t, x, y, z) in the
        world frame; the core's ``Episode.distance`` is its x at the end minus its x at the
        start (the robot's start position, whatever the world origin is)."""
        ...


class SimulatorFactory(Protocol):
    """``register("mysim", factory)``: called once per worker process with ``cfg.sim``."""

    def __call__(self, sim_cfg: DictConfig, /) -> Simulator: ...


@runtime_checkable
class GaitModel(Protocol):
    """Turns a chromosome into joint targets; owns the genes' names and bounds."""

    @property
    def layout(self) -> GeneLayout: ...

    def reference(self) -> FloatArray:
        """A chromosome within the bounds (the model's hand-made gait)."""
        ...

    def initial_population(self, n: int, rng: np.random.Generator) -> FloatArray:
        """``(n, layout.size)`` float64 chromosomes within the bounds, drawn from ``rng`` only."""
        ...

    def trajectory(self, chromosome: FloatArray, seconds: float) -> JointTrajectory:
        """Joint targets from t=0 to ``seconds``."""
        ...


class GaitModelFactory(Protocol):
    def __call__(self, gait_cfg: DictConfig, /) -> GaitModel: ...


class FitnessFunction(Protocol):
    """``function(episode, cfg.fitness) -> float`` to maximise.

    Never called on a failed episode (``termination == "failed"``): the core scores those 0.
    A non-finite return value makes the evaluation failed (and 0) too.
    """

    def __call__(self, episode: Episode, cfg: DictConfig, /) -> float: ...


class OptimizerFactory(Protocol):
    """``factory(cfg.optimizer, layout, initial_population, seed) -> pymoo Algorithm``.

    The contract (checked by :func:`gaitbench.testing.check_optimizer`):

    * ``initial_population`` is float64 ``(pop_size, layout.size)`` within the bounds, the same
      for every optimiser of a seed; the first ``ask()`` must return exactly it;
    * the algorithm is built with ``termination=NoTermination()``: the core owns the budget and
      calls ``algorithm.setup(problem, seed=seed, verbose=False)`` itself, then ``ask()`` /
      ``tell(infills=population)`` with ``F = -fitness`` (pymoo minimises);
    * every later ``ask()`` returns ``pop_size`` individuals within the bounds (``None`` or an
      empty population ends the run early); the last one may be cut to fit the budget;
    * after each ``tell``, ``algorithm.pop`` holds evaluated individuals (X and F): their
      fitness is the generation's max/mean/min (Fig. 5) and their distinct share is logged;
    * the algorithm pickles (a checkpoint after every generation) and, unpickled, continues
      bit-identically; one that cannot raises :class:`NotResumable` when unpickled;
    * the same seed gives the same run: draw randomness from ``seed`` only.

    A factory that declares a ``sample`` parameter also gets ``sample(n, rng)``, the problem's
    initial distribution; one that declares ``budget`` gets the run's evaluation budget.
    """

    def __call__(
        self, cfg: DictConfig, layout: GeneLayout, initial_population: FloatArray, seed: int, /
    ) -> Algorithm: ...


class SamplingOptimizerFactory(Protocol):
    """An :class:`OptimizerFactory` that also draws from the problem's initial distribution."""

    def __call__(
        self,
        cfg: DictConfig,
        layout: GeneLayout,
        initial_population: FloatArray,
        seed: int,
        sample: Callable[[int, np.random.Generator], FloatArray],
    ) -> Algorithm: ...


@runtime_checkable
class Evaluator(Protocol):
    """Spreads a population's episodes over cores; returns one evaluation per row, in order.

    A run with perturbed worlds also passes ``worlds``, one :class:`gaitbench.world.World` per
    row (the row's chromosome is simulated in it); a nominal run passes chromosomes alone.
    """

    def evaluate(
        self, chromosomes: FloatArray, worlds: list[Any] | None = None
    ) -> list[Evaluation]: ...

    def close(self) -> None: ...


class EvaluatorFactory(Protocol):
    def __call__(self, cfg: DictConfig, /) -> Evaluator: ...


class Tracker(Protocol):
    """Receives a run's lifecycle; each method is a ``@hookimpl`` of the hook of its name.

    Raise :class:`TrackerUnavailable` from any of them when the store stops answering.
    """

    def gaitbench_run_start(self, run: RunInfo) -> None: ...

    def gaitbench_evaluation_end(self, run: RunInfo, evaluation: Evaluation) -> None: ...

    def gaitbench_generation_end(self, run: RunInfo, generation: GenerationSummary) -> None: ...

    def gaitbench_run_end(self, run: RunInfo, status: str, result: RunResult | None) -> None: ...


class TrackerFactory(Protocol):
    def __call__(self, tracker_cfg: DictConfig, /) -> Tracker: ...


class Register(Protocol):
    """The ``register`` callback of the ``gaitbench_register_<kind>`` hooks."""

    def __call__(self, name: str, obj: Any, /) -> None: ...


class ConfigRegister(Protocol):
    """The ``register`` callback of ``gaitbench_register_configs``: ``(group, name, node)``."""

    def __call__(self, group: str, name: str, node: Any, /) -> None: ...


class NotResumable(CheckpointError):
    """Raise from ``__setstate__`` of an optimiser whose state is not all in the checkpoint
    (an external database, say): ``resume=`` then refuses in one line saying why."""


def __getattr__(name: str) -> Any:
    """pymoo's ``Algorithm``, imported on first use (pymoo costs a second at start-up)."""
    if name == "Algorithm":
        from pymoo.core.algorithm import Algorithm

        return Algorithm
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
