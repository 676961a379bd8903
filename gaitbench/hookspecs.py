"""Every hook a gaitbench plugin can implement.

Two kinds of hook, as in pytest and Simon Willison's ``llm``:

* **Registration hooks** (``gaitbench_register_*``) receive a ``register`` callback
  built by gaitbench. A plugin calls it once per thing it provides. The host owns
  names and rejects duplicates loudly.
* **Lifecycle hooks** (``gaitbench_run_start`` ... ``gaitbench_run_end``) are called
  on objects registered for one run, such as the MLflow tracker or the progress
  bar, so that trackers and reporters are plugins too.

Plugins are found through the ``gaitbench`` entry-point group. Keep module-level
imports light: import pydrake, mlflow or ray inside the factories you register.

What each factory must build is a :class:`typing.Protocol` in :mod:`gaitbench.api` (named on
each hook below), with the records they exchange and the base config dataclasses;
:mod:`gaitbench.testing` checks the contracts and ``docs/plugins.md`` explains them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:
    from gaitbench.records import Evaluation, GenerationSummary, RunInfo

hookspec = pluggy.HookspecMarker("gaitbench")
hookimpl = pluggy.HookimplMarker("gaitbench")

# --- registration ------------------------------------------------------------


@hookspec
def gaitbench_register_simulators(register: Callable[..., None]) -> None:
    """Register simulators.

    :param register: call ``register(name, factory)``; ``factory(sim_cfg)`` returns an
        object with ``run_episode(trajectory: JointTrajectory) -> Episode``
        (:class:`gaitbench.api.SimulatorFactory`, :class:`gaitbench.api.Simulator`).

    Called once when the plugin manager loads. The factory runs once per worker
    process, so it may build expensive state (a Drake diagram) and reuse it.
    """


@hookspec
def gaitbench_register_gait_models(register: Callable[..., None]) -> None:
    """Register gait models.

    :param register: call ``register(name, factory)``; ``factory(gait_cfg)`` returns an
        object with ``layout`` (a :class:`gaitbench.genome.GeneLayout`),
        ``reference()``, ``initial_population(n, rng)`` and
        ``trajectory(chromosome, seconds) -> JointTrajectory`` (:class:`gaitbench.api.GaitModel`).
    """


@hookspec
def gaitbench_register_fitness_functions(register: Callable[..., None]) -> None:
    """Register fitness functions.

    :param register: call ``register(name, function)``; ``function(episode, fitness_cfg)``
        returns a float to maximise (:class:`gaitbench.api.FitnessFunction`). It is never called
        on a failed episode: the core scores those 0.
    """


@hookspec
def gaitbench_register_optimizers(register: Callable[..., None]) -> None:
    """Register optimisers.

    :param register: call ``register(name, factory)``;
        ``factory(optimizer_cfg, layout, initial_population, seed)`` returns a pymoo
        ``Algorithm`` that gaitbench drives by ask and tell on a minimisation
        problem whose objective is the negated fitness. A factory that declares a
        ``sample`` parameter also gets ``sample(n, rng) -> (n, n_genes)``, which draws
        from the problem's initial distribution (``optimizer=resample`` does); one that declares
        ``budget`` gets the run's evaluation budget. The whole contract (first ask, sizes,
        ``NoTermination``, ``pop``, pickling) is :class:`gaitbench.api.OptimizerFactory`.
    """


@hookspec
def gaitbench_register_evaluators(register: Callable[..., None]) -> None:
    """Register evaluators (how a population's episodes are spread over cores).

    :param register: call ``register(name, factory)``; ``factory(cfg)`` receives the
        whole run config and returns an object with
        ``evaluate(chromosomes) -> list[Evaluation]`` and ``close()``
        (:class:`gaitbench.api.Evaluator`).
    """


@hookspec
def gaitbench_register_trackers(register: Callable[..., None]) -> None:
    """Register trackers (where a run's params, metrics and artifacts go).

    :param register: call ``register(name, factory)``; ``factory(tracker_cfg)`` returns
        an object implementing the lifecycle hooks below with ``@hookimpl``
        (:class:`gaitbench.api.Tracker`).
    """


@hookspec
def gaitbench_register_run_stores(register: Callable[..., None]) -> None:
    """Register run stores (how the commands and ``resume=<run id>`` read tracked runs back).

    :param register: call ``register(name, factory)`` with the name of the tracker whose runs
        it reads; ``factory(tracker_cfg, location)`` returns a
        :class:`gaitbench.results.store.RunStore`. ``location`` (a command's ``--tracking-uri``)
        replaces where ``tracker_cfg`` says the store is, when it is not None.
    """


@hookspec
def gaitbench_register_recorders(register: Callable[..., None]) -> None:
    """Register recorders: the optional capability of a simulator to show an episode
    (``python -m gaitbench replay``, and the pictures logged with every run).

    :param register: call ``register(sim_name, factory)``; ``factory(sim_cfg, page: bool)``
        returns a simulator (``run_episode(trajectory) -> Episode``, bit-identical to the
        plain one) that also records, with ``recording(goal_distance) -> Recording``
        (:class:`gaitbench.replay.Recording`: neutral stick-figure ``Frames`` and, with
        ``page``, a self-contained HTML animation). A simulator without one has no replay.
    """


@hookspec
def gaitbench_register_configs(register: Callable[..., None]) -> None:
    """Contribute Hydra config options.

    :param register: call ``register(group, name, node)`` with a dataclass (or dict)
        ``node``; it is stored in Hydra's ConfigStore with the plugin as provider, so
        ``sim=<name>`` works with no edit to gaitbench. Called before Hydra composes. A group
        and name that another package (or gaitbench's own ``conf/``) already has is refused.
        Declare single-key ranges on the dataclass fields with :func:`gaitbench.checks.ranged`;
        extend the group's base in :mod:`gaitbench.api` (``OptimizerConfig``, ...).
    """


@hookspec
def gaitbench_check_config(cfg: Any) -> None:
    """Validate the part of the composed run config this plugin owns: the rules across keys
    (single-key ranges and unknown keys are checked from the schema, before this hook).

    :param cfg: the whole composed config (a DictConfig).
    :raises ValueError: naming the key, the bad value and what is allowed.

    Called before anything is simulated or tracked, so a bad value costs nothing.
    """


@hookspec
def gaitbench_upgrade_run_config(cfg: Any) -> None:
    """Give a logged run config, in place, the keys it predates, with the values it ran with.

    :param cfg: a run's whole config as read back from its ``config.yaml`` (a DictConfig).

    Called by ``replay`` and ``crosscheck`` before they simulate a stored run. A plugin that
    adds a setting which changes results fills it in for older runs with the value that
    reproduces them, so that those commands simulate what the run simulated.
    """


@hookspec
def gaitbench_resolve_config(cfg: Any) -> None:
    """Make, in place, the values of this plugin's section that depend on where the run was
    launched absolute (a relative store path, say), so that the config saved with the run
    and its checkpoint means the same from any directory. Called once, after the checks.
    """


@hookspec
def gaitbench_sweep_start(config: Any) -> None:
    """A Hydra multirun begins (``config`` holds ``hydra.sweep.dir``): e.g. a tracker opens
    the parent run its jobs nest under. Called by :class:`gaitbench.sweep.SweepCallback`."""


@hookspec
def gaitbench_sweep_summary(config: Any, summary: Any, final: bool) -> None:
    """The sweep's answer, for a tracker to show beside its runs (e.g. on the parent run).

    :param config: the sweep's config (a job's, after a job; ``hydra.sweep.dir`` in both).
    :param summary: a :class:`gaitbench.sweep.SweepSummary`, computed once by the core from the
        tracker's run store: its ``answer`` (a :class:`gaitbench.analysis.headline.Headline`)
        and how many jobs finished and did not.
    :param final: False after a job finishes (at most every ``gaitbench.sweep.PUBLISH_EVERY``
        seconds, from the finished jobs' final metrics), True once as the sweep ends (the jobs
        read whole, with the benchmark section's full verdict), before ``gaitbench_sweep_end``.
        Not called while no job of the sweep has finished in the tracker's store.
    """


@hookspec
def gaitbench_sweep_end(config: Any, stopped: str | None) -> None:
    """A Hydra multirun ended. ``stopped`` is None when every job returned, else why the sweep
    stopped short: ``"FAILED"`` (a job's error, a config error included) or ``"KILLED"`` (an
    interrupt); a tracker ends the sweep's parent run with that status."""


class TrackerUnavailable(RuntimeError):
    """Raise from a lifecycle hook when the tracker's store stopped answering.

    The run stops at once, keeping the checkpoint of the last generation that was fully
    tracked; the message says how to resume once the store is back.
    """


# --- lifecycle (called on the objects registered for one run) -----------------


@hookspec
def gaitbench_run_start(run: RunInfo) -> None:
    """A run begins: ``run`` holds the resolved config, gene layout and seed.

    Raise to refuse the run (e.g. an unreachable tracking server) before any
    episode is simulated.
    """


@hookspec
def gaitbench_evaluation_end(run: RunInfo, evaluation: Evaluation) -> None:
    """One individual was evaluated (simulated, or reused from the cache)."""


@hookspec
def gaitbench_generation_end(run: RunInfo, generation: GenerationSummary) -> None:
    """A generation's fitness values are known and the optimiser has been told."""


@hookspec
def gaitbench_run_end(run: RunInfo, status: str, result: Any) -> None:
    """A run ended. ``status`` is ``FINISHED``, ``FAILED`` or ``KILLED``.

    ``result`` is the :class:`gaitbench.run.RunResult`, or ``None`` if the run failed.
    """
