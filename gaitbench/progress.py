"""The terminal view of a run: a progress bar over evaluations and a summary at the end."""

from __future__ import annotations

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from gaitbench.commands import plural
from gaitbench.hookspecs import hookimpl
from gaitbench.results.schema import ROBUSTNESS_PREFIX

#: A best gait whose true value differs from its fitness as optimised by more than this is
#: flagged in the summary. The default fitness (Eq. 3) is distance over the
#: 1.70-m course, and a step counts as faithful when walkers' distances agree within 5 %
#: (docs/simulator.md): 5 % of the course is 0.085 m, 0.05 of fitness. A larger gap means the
#: run's step misjudged the gait.
FINAL_GAP_FLAG = 0.05


class ProgressReporter:
    """Lifecycle hooks that draw progress on stderr; registered for one run by the CLI."""

    def __init__(self, console: Console | None = None) -> None:
        self.console = console or Console(stderr=True)
        self.progress: Progress | None = None

    @hookimpl
    def gaitbench_run_start(self, run) -> None:
        from gaitbench.config import evaluation_budget

        budget = evaluation_budget(run.cfg)
        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("best {task.fields[best]:.3f}"),
            TimeElapsedColumn(),
            console=self.console,
            transient=False,
        )
        self.progress.start()
        self.task = self.progress.add_task("evaluations", total=budget, best=float("nan"))

    @hookimpl
    def gaitbench_evaluation_end(self, run, evaluation) -> None:
        if self.progress is not None:
            self.progress.advance(self.task)

    @hookimpl
    def gaitbench_generation_end(self, run, generation) -> None:
        if self.progress is not None:
            self.progress.update(
                self.task,
                completed=generation.evaluations_requested,
                best=generation.best_fitness,
                description=f"generation {generation.generation}",
            )

    @hookimpl
    def gaitbench_run_end(self, run, status, result) -> None:
        if self.progress is not None:
            self.progress.stop()
        if result is None:
            self.console.print(f"[red]run {status}[/red]; output in {run.output_dir}")
            return
        best = result.best_evaluation
        table = Table(title=f"gaitbench run {status}", show_header=False)
        table.add_column()
        table.add_column()
        for label, value in (
            ("best fitness", f"{result.best_fitness:.4f}"),
            ("distance / speed", f"{best.distance:.3f} m / {best.speed:.3f} m/s"),
            ("lateral drift", f"{best.lateral_drift:+.3f} m"),
            ("ended by", best.termination),
            (
                "evaluations (episodes simulated)",
                f"{result.evaluations_requested} ({result.episodes_simulated})",
            ),
            budget_row(run.cfg),
            ("wall time", f"{result.wall_seconds:.1f} s"),
            *final_rows(result.finish.true_value, float(run.cfg.sim.get("time_step", 0.001))),
            *robustness_rows(result.finish.metrics),
        ):
            table.add_row(label, value)
        for label, value in run.tracked_as.items():
            table.add_row(label, value)
        self.console.print(table)
        # Below the table, unwrapped: a path cut or folded by the table cannot be copied.
        self.console.print(f"artifacts: {run.output_dir}", soft_wrap=True, highlight=False)


def budget_row(cfg) -> tuple[str, str]:
    """The summary's line on the budget and where it came from: ``optimizer.generations``,
    when set, replaces ``budget.evaluations`` (docs/config-checks.md), and the line says so."""
    from gaitbench.config import evaluation_budget

    budget, generations = evaluation_budget(cfg), cfg.optimizer.get("generations")
    if generations is None:
        return ("budget", f"{plural(budget, 'evaluation')} (budget.evaluations)")
    source = f"{plural(budget, 'evaluation')}: optimizer.generations={generations} x pop_size "
    source += str(cfg.optimizer.pop_size)
    if cfg.budget.evaluations is not None:
        source += f" (budget.evaluations={cfg.budget.evaluations} not used)"
    return ("budget", source)


def robustness_rows(metrics: dict[str, float]) -> list[tuple[str, str]]:
    """The summary's line on the robustness map drawn at the end (its survival shares among the
    end stage's ``metrics``), none when it was not."""
    shares = ", ".join(
        f"{key.removeprefix(ROBUSTNESS_PREFIX)} {value:.0%}"
        for key, value in metrics.items()
        if key.startswith(ROBUSTNESS_PREFIX)
    )
    if not shares:
        return []
    return [("robustness map survived", shares)]


def final_rows(check, run_step: float) -> list[tuple[str, str]]:
    """The summary's lines on the true value (gaitbench.final), none when it is off: the best
    gait's mean fitness over the held-out worlds at the final step, and in words how far it is
    from its fitness as optimised, flagged beyond :data:`FINAL_GAP_FLAG`."""
    if check is None:
        return []
    best, fast = check.true[0], check.fast[0]
    final_ms, run_ms = f"{check.time_step * 1e3:g} ms", f"{run_step * 1e3:g} ms"
    gap = best.fitness - fast.fitness
    if gap == 0:
        versus = "as optimised"
    else:
        versus = (
            f"{abs(gap):.4f} {'above' if gap > 0 else 'below'} its {fast.fitness:.4f} as "
            f"optimised at {run_ms}"
        )
    if abs(gap) > FINAL_GAP_FLAG:
        versus = (
            f"[bold yellow]{versus}: more than {FINAL_GAP_FLAG:g} apart, so the run's {run_ms} "
            f"episode misjudged this gait; trust the true value[/bold yellow]"
        )
    rows = [
        (
            f"true value ({plural(check.worlds, 'world')} at {final_ms})",
            f"{best.fitness:.4f}, {versus}; survived {best.worlds_survived:.0%}",
        ),
        ("true value cost", f"{plural(check.episodes, 'episode')}, {check.wall_seconds:.1f} s"),
    ]
    if len(check.true) > 1:
        rows.insert(1, (f"best of top {len(check.true)}", f"{check.best_true.fitness:.4f}"))
    return rows
