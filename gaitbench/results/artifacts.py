"""The files every run writes into its output folder, whatever the tracker: ``config.yaml``,
``evaluations.csv`` (after every generation), and at the end ``best_chromosome.json``, beside
what the end stage wrote (:mod:`gaitbench.finish`: figures, the replay's pictures, the
robustness map).

:class:`RunFiles` is registered by the run loop for every run, before the tracker; its
``gaitbench_run_start`` and ``gaitbench_run_end`` run first, so a tracker finds every file
listed and only has to send them (``RunInfo.files``).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from omegaconf import OmegaConf

from gaitbench.hookspecs import hookimpl
from gaitbench.lineage import FILE as LINEAGE_FILE
from gaitbench.results import schema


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
        run.files.update(result.finish.files)
