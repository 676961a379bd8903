"""The files every run writes into its output folder, whatever the tracker: ``config.yaml``,
``evaluations.csv`` (after every generation), and at the end ``best_chromosome.json``,
``convergence.png``, ``best_step.png`` and the replay's pictures (``replay/``).

:class:`RunFiles` is registered by the run loop for every run, before the tracker; its
``gaitbench_run_start`` and ``gaitbench_run_end`` run first, so a tracker finds the files
written and only has to send them (``RunInfo.files``).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from omegaconf import OmegaConf

from gaitbench.hookspecs import hookimpl
from gaitbench.lineage import FILE as LINEAGE_FILE
from gaitbench.results import schema
from gaitbench.world import perturbed_keys, world_section


def write_evaluations(rows: list[dict], path: Path) -> Path:
    """``evaluations.csv``: one row per evaluation, columns :data:`schema.EVALUATION_COLUMNS`."""
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=schema.EVALUATION_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    return path


def best_chromosome(run, result) -> dict:
    """``best_chromosome.json``: the best fitness, its genes by name and its evaluation."""
    genes = zip(run.layout.names, map(float, result.best_chromosome), strict=True)
    return {
        "fitness": result.best_fitness,
        "genes": dict(genes),
        "evaluation": schema.evaluation_row(result.best_evaluation),
    }


def plot_convergence(result, path: Path, title: str = "") -> Path:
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


def in_multirun() -> bool:
    """Whether this is a job of a Hydra multirun (whose report draws the comparison)."""
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        return HydraConfig.get().mode == RunMode.MULTIRUN
    except (ImportError, ValueError):  # not inside a Hydra job
        return False


class RunFiles:
    """Lifecycle hooks that write a run's files; registered by :func:`gaitbench.run.run`."""

    def __init__(self) -> None:
        self.rows: list[dict] = []

    @hookimpl(tryfirst=True)
    def gaitbench_run_start(self, run) -> None:
        self.rows = [schema.evaluation_row(e) for e in run.evaluations]
        if not run.resumed:
            config = run.output_dir / schema.CONFIG
            config.write_text(OmegaConf.to_yaml(run.cfg, resolve=True))

    @hookimpl
    def gaitbench_evaluation_end(self, run, evaluation) -> None:
        self.rows.append(schema.evaluation_row(evaluation))

    @hookimpl
    def gaitbench_generation_end(self, run, generation) -> None:
        self._write_rows(run)

    def _write_rows(self, run) -> None:
        if self.rows:
            run.files.setdefault(
                write_evaluations(self.rows, run.output_dir / schema.EVALUATIONS), ""
            )

    @hookimpl(tryfirst=True)
    def gaitbench_run_end(self, run, status, result) -> None:
        if result is not None:
            self._write_result(run, result)
        self._write_rows(run)
        lineage = run.output_dir / LINEAGE_FILE  # the core writes it just before
        if lineage.is_file():
            run.files[lineage] = ""
        # So that resume=<run id> works from another machine; a finished run is not resumed,
        # and its checkpoint (the biggest file) stays in its folder only.
        checkpoint = run.output_dir / schema.CHECKPOINT
        if status != "FINISHED" and checkpoint.is_file():
            run.files[checkpoint] = ""

    def _write_result(self, run, result) -> None:
        out = run.output_dir
        best = out / schema.BEST_CHROMOSOME
        best.write_text(json.dumps(best_chromosome(run, result), indent=1))
        run.files[best] = ""
        policy = run.cfg.tracker.get("figures", "single_runs")
        if policy == "never" or (policy == "single_runs" and in_multirun()):
            return
        optimizer = run.cfg.optimizer.get("name", run.cfg.optimizer.plugin)
        title = f"{optimizer}, seed {run.seed}: best fitness {result.best_fitness:.3f}"
        run.files[plot_convergence(result, out / schema.CONVERGENCE, title)] = ""
        plot_step = getattr(run.gait, "plot_step", None)
        if plot_step is not None:
            run.files[plot_step(result.best_chromosome, out / schema.BEST_STEP)] = ""
        self._write_replay(run, result)

    def _write_replay(self, run, result) -> None:
        """The replay's pictures (the page too with ``tracker.replay_html``), when the simulator
        can record and ``tracker.log_replay`` (default true) asks for them."""
        from gaitbench import plugins, replay

        tracker = run.cfg.tracker
        recordable = run.cfg.sim.plugin in plugins.registry().entries["recorder"]
        if not (recordable and tracker.get("log_replay", True)):
            return
        try:
            rendered = replay.render(
                run.cfg,
                result.best_chromosome,
                run.output_dir / schema.REPLAY_DIR,
                joints=False,
                html=tracker.get("replay_html", False),
                run_id=next(iter(run.tracked_as.values()), None),
            )
        except Exception as error:  # noqa: BLE001 - pictures must never fail a finished run
            print(f"gaitbench: replay not logged: {error}", file=sys.stderr)
            return
        for path in rendered.files:
            run.files[path] = schema.REPLAY_DIR
        world = world_section(run.cfg)
        if int(world.samples) > 1 or perturbed_keys(world):
            return  # the replay is the nominal world; the run scored its best in other worlds
        logged = schema.evaluation_row(result.best_evaluation)
        for line in replay.differences(logged, rendered.evaluation):
            print(f"gaitbench: replay differs from the run's best: {line}", file=sys.stderr)
