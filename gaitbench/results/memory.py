"""A run store held in memory: the reference implementation of
:class:`gaitbench.results.store.RunStore`, for tests and notebooks (nothing survives the process).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from gaitbench.results.schema import CHECKPOINT, RunRecord, Sweep, span_seconds
from gaitbench.results.store import StoreError


@dataclass
class MemoryRun:
    """One stored run: a job (with its :class:`RunRecord`) or a sweep's parent (without)."""

    run_id: str
    experiment: str
    record: RunRecord | None = None
    parent: str | None = None
    status: str = "FINISHED"
    #: A parent's own start and end (ms); a job's are in its record.
    start_ms: int = 0
    end_ms: int | None = None
    #: Artifact path -> content.
    artifacts: dict[str, bytes] = field(default_factory=dict)
    #: Metrics logged to a parent (a job's go into ``record.final``).
    metrics: dict[str, float] = field(default_factory=dict)


class MemoryRunStore:
    """Runs added with :meth:`add`, found as the MLflow store finds them (same errors)."""

    location = "memory"

    def __init__(self, runs: list[MemoryRun] = ()) -> None:
        self.runs: dict[str, MemoryRun] = {}
        for run in runs:
            self.add(run)

    def add(self, run: MemoryRun) -> MemoryRun:
        self.runs[run.run_id] = run
        return run

    def _run(self, run_id: str) -> MemoryRun:
        if run_id not in self.runs:
            raise StoreError(f"no run {run_id!r} in this store")
        return self.runs[run_id]

    def sweep_of(self, folder: Path, light: bool = False) -> Sweep | None:
        """None: no multirun writes to a store in memory."""
        return None

    def check_run(self, run_id: str) -> None:
        self._run(run_id)

    def fetch(self, run_id: str, name: str, folder: Path) -> Path | None:
        content = self._run(run_id).artifacts.get(name)
        if content is None:
            return None
        path = Path(folder) / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content)
        return path

    def log_metrics(self, run_id: str, values: dict[str, float]) -> None:
        run = self._run(run_id)
        (run.record.final if run.record else run.metrics).update(values)

    def log_artifacts(self, run_id: str, path: Path, artifact_path: str) -> None:
        run, path = self._run(run_id), Path(path)
        files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
        for file in files:
            relative = file.relative_to(path) if path.is_dir() else Path(file.name)
            run.artifacts[str(Path(artifact_path) / relative)] = file.read_bytes()

    def find_checkpoint(self, run_id: str, workdir: Path) -> Path | None:
        if run_id not in self.runs:
            return None
        workdir.mkdir(parents=True, exist_ok=True)
        return self.fetch(run_id, CHECKPOINT, workdir)

    def browse_hint(self, experiment_id: str) -> str | None:
        return None

    def sweep_command(self, parent_id: str) -> str | None:
        return None

    def sweep(self, target: str) -> Sweep:
        parent = self.runs.get(target)
        if parent is not None:
            experiment = parent.experiment
            jobs = [r for r in self.runs.values() if r.parent == target]
            if not jobs and parent.record is None:
                raise StoreError(f"run {target} has no child runs and is not a gaitbench job run")
            jobs = jobs or [parent]
        else:
            runs = [r for r in self.runs.values() if r.experiment == target]
            if not runs:
                raise StoreError(
                    f"{target!r} is neither a run id nor an experiment name in this store"
                )
            jobs = [r for r in runs if r.parent is None and r.record is not None]
            if not jobs:
                parents = [r.run_id for r in runs if r.record is None]
                hint = f"; its sweeps' parent runs: {', '.join(parents)}" if parents else ""
                raise StoreError(f"experiment {target!r} has no top-level job runs to report{hint}")
            experiment = target
        finished = [r for r in jobs if r.status == "FINISHED"]
        if not finished:
            raise StoreError(f"{target!r}: none of its {len(jobs)} job runs has finished")
        records = [r.record for r in jobs]
        if parent is not None and parent.record is None:
            seconds = span_seconds(
                [parent.start_ms], [parent.end_ms or max(r.end_ms or 0 for r in records)]
            )
        else:
            seconds = span_seconds([r.start_ms for r in records], [r.end_ms for r in records])
        return Sweep(
            target=target,
            location=self.location,
            experiment_id=experiment,
            parent_id=target if parent is not None else None,
            runs=[r.record for r in finished],
            skipped=[(r.run_id, r.status) for r in jobs if r.status != "FINISHED"],
            sweep_seconds=seconds,
        )
