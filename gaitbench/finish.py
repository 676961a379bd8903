"""The end of a finished run: the ordered steps between its last generation and
``gaitbench_run_end``, switched in one config section (``finish``).

Each step reads the finished run and adds what it made (metrics, files, the true value) to
one :class:`gaitbench.records.Finish`, the run result's ``finish``; trackers send that and
compute nothing. In order (:data:`STEPS`):

1. ``true_value``: the recommended gaits scored in held-out worlds (:mod:`gaitbench.final`),
   with ``sim.final_time_step`` set;
2. ``robustness_map``: the best gait's map on the run's own evaluator
   (:mod:`gaitbench.robustness`), with ``finish.robustness_map``;
3. ``figures``: ``convergence.png`` and ``best_step.png``, in the runs ``finish.figures`` names;
4. ``replay``: the best gait re-simulated by the simulator's recorder, its filmstrip and torso
   path (:mod:`gaitbench.replay`), with ``finish.replay`` in those runs.

What the first two measure is part of the run's result, so their error fails the run. The
pictures never do: a failed picture step is one line on stderr and a name in
``Finish.failed``, and the run stays FINISHED.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gaitbench import plugins, replay, robustness
from gaitbench.config import finish_section
from gaitbench.final import true_values
from gaitbench.records import Evaluation, Finish, RunInfo, RunResult
from gaitbench.results import schema
from gaitbench.world import perturbed_keys, world_section


@dataclass
class Ending:
    """What the steps read of a finished run; they add to ``finish``."""

    run: RunInfo
    result: RunResult
    #: The run's evaluator, still open (the robustness map spreads its episodes over it).
    evaluator: Any
    #: Every evaluation of the run with its genome (the true value's candidates).
    scored: Callable[[], list[tuple[np.ndarray, Evaluation]]]
    finish: Finish


@dataclass(frozen=True)
class Step:
    """One step: ``wanted(cfg)`` says whether it runs, ``make(ending)`` does it."""

    name: str
    wanted: Callable[[Any], bool]
    make: Callable[[Ending], None]
    #: Whether its error fails the run (what it measures is part of the result).
    required: bool


def in_multirun() -> bool:
    """Whether this is a job of a Hydra multirun (whose report draws the comparison)."""
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        return HydraConfig.get().mode == RunMode.MULTIRUN
    except (ImportError, ValueError):  # not inside a Hydra job
        return False


def draws_pictures(cfg: Any) -> bool:
    """``finish.figures``: whether this run draws its pictures."""
    policy = finish_section(cfg).figures
    return policy == "always" or (policy == "single_runs" and not in_multirun())


def plot_convergence(result: RunResult, path: Path, title: str = "") -> Path:
    """Fig. 5 for one run: max, min, mean and best fitness per generation. Best so far is drawn
    under the population's max (they coincide under elitism), so that both stay visible."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    generations = [g.generation for g in result.generations]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(
        generations,
        [g.best_fitness for g in result.generations],
        "-",
        color="0.75",
        lw=5,
        label="best so far",
    )
    for key, style, color in (
        ("max_fitness", "-o", "tab:green"),
        ("mean_fitness", "--", "tab:blue"),
        ("min_fitness", ":", "tab:red"),
    ):
        ax.plot(
            generations,
            [g.stats[key] for g in result.generations],
            style,
            color=color,
            ms=3,
            label=key.split("_")[0] + " of the generation",
        )
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def score_true_value(ending: Ending) -> None:
    cfg, result = ending.run.cfg, ending.result
    check = true_values(cfg, result.best_chromosome, ending.scored())
    ending.finish.true_value = check
    ending.finish.metrics.update(schema.true_metrics(check))


def map_robustness(ending: Ending) -> None:
    """The map's files go in the run's ``robustness/`` folder, its survival shares are metrics."""
    run = ending.run
    grid = robustness.grid_of(run.cfg.robustness)
    gaits = robustness.gaits_of(run.gait, ending.result.best_chromosome)
    table = robustness.simulate(gaits, grid, ending.evaluator)
    name = f"{run.cfg.optimizer.get('name', run.cfg.optimizer.plugin)}, seed {run.seed}"
    folder = run.output_dir / schema.ROBUSTNESS_DIR
    paths, metrics = robustness.write(table, grid, folder, robustness.title(name, run.cfg))
    ending.finish.files.update(dict.fromkeys(paths, schema.ROBUSTNESS_DIR))
    ending.finish.metrics.update(metrics)


def draw_figures(ending: Ending) -> None:
    run, result, files = ending.run, ending.result, ending.finish.files
    optimizer = run.cfg.optimizer.get("name", run.cfg.optimizer.plugin)
    title = f"{optimizer}, seed {run.seed}: best fitness {result.best_fitness:.3f}"
    files[plot_convergence(result, run.output_dir / schema.CONVERGENCE, title)] = ""
    plot_step = getattr(run.gait, "plot_step", None)
    if plot_step is not None:
        files[plot_step(result.best_chromosome, run.output_dir / schema.BEST_STEP)] = ""


def render_replay(ending: Ending) -> None:
    """The replay's pictures (the page too with ``finish.replay_html``); a replayed outcome that
    differs from the run's best, in the nominal world it was scored in, is a warning."""
    run, result = ending.run, ending.result
    rendered = replay.render(
        run.cfg,
        result.best_chromosome,
        run.output_dir / schema.REPLAY_DIR,
        joints=False,
        html=finish_section(run.cfg).replay_html,
        run_id=next(iter(run.tracked_as.values()), None),
    )
    ending.finish.files.update(dict.fromkeys(rendered.files, schema.REPLAY_DIR))
    world = world_section(run.cfg)
    if int(world.samples) > 1 or perturbed_keys(world):
        return  # the replay is the nominal world; the run scored its best in other worlds
    logged = schema.evaluation_row(result.best_evaluation)
    for line in replay.differences(logged, rendered.evaluation):
        print(f"gaitbench: replay differs from the run's best: {line}", file=sys.stderr)


def replays(cfg: Any) -> bool:
    """``finish.replay`` in a run that draws pictures, on a simulator that can record."""
    recordable = cfg.sim.plugin in plugins.registry().entries["recorder"]
    return recordable and finish_section(cfg).replay and draws_pictures(cfg)


#: The steps, in the order they run.
STEPS = (
    Step(
        "true_value",
        lambda cfg: cfg.sim.get("final_time_step") is not None,
        score_true_value,
        required=True,
    ),
    Step(
        "robustness_map",
        lambda cfg: finish_section(cfg).robustness_map,
        map_robustness,
        required=True,
    ),
    Step("figures", draws_pictures, draw_figures, required=False),
    Step("replay", replays, render_replay, required=False),
)


def run_steps(
    run: RunInfo,
    result: RunResult,
    evaluator: Any,
    scored: Callable[[], list[tuple[np.ndarray, Evaluation]]],
    steps: tuple[Step, ...] = STEPS,
) -> Finish:
    """Run the wanted ``steps`` of a finished run in order; what they made, in one record."""
    ending = Ending(run, result, evaluator, scored, Finish())
    for step in steps:
        if not step.wanted(run.cfg):
            continue
        try:
            step.make(ending)
        except Exception as error:  # noqa: BLE001 - a picture step's error: one line
            if step.required:
                raise
            reason = f"{type(error).__name__}: {error}".splitlines()[0]
            ending.finish.failed[step.name] = reason
            print(f"gaitbench: {step.name} not logged: {reason}", file=sys.stderr)
    return ending.finish
