"""The MLflow run store: what the MLflow tracker wrote, read back for the commands
(``report``, ``export``, ``replay``, ``crosscheck``) and for ``resume=<run id>``.

It reads through ``MlflowClient`` only (search_runs, get_metric_history, download_artifacts),
so any machine that reaches the store can report. Child runs are grouped by their
``optimizer`` tag; their seeds are the repetitions.
"""

from __future__ import annotations

import csv
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from gaitbench_plugins.mlflow.connection import (
    CHECKPOINT_TAG,
    PARENT_ID_FILE,
    check_reachable,
    connect,
    resolve_tracking_uri,
    runs_table_link,
    sqlite_path,
)

from gaitbench.results import schema
from gaitbench.results.schema import RunRecord, Sweep, span_seconds
from gaitbench.results.store import StoreError


def _all_runs(client: Any, experiment_id: str, filter_string: str = "") -> list:
    runs, token = [], None
    while True:
        page = client.search_runs([experiment_id], filter_string, page_token=token)
        runs.extend(page)
        token = page.token
        if not token:
            return runs


def _history(client: Any, run_id: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, values) of a metric, one value per step (the latest logged, as after a resume),
    under its current name or, for a run logged before it, an old one (``schema.ALIASES``)."""
    latest: dict[int, tuple[int, float]] = {}
    history: list = []
    for name in schema.stored_names(key):
        history = client.get_metric_history(run_id, name)
        if history:
            break
    for metric in history:
        if metric.step not in latest or metric.timestamp >= latest[metric.step][0]:
            latest[metric.step] = (metric.timestamp, metric.value)
    steps = np.array(sorted(latest), dtype=float)
    return steps, np.array([latest[int(s)][1] for s in steps], dtype=float)


class MlflowRunStore:
    """A :class:`gaitbench.results.store.RunStore` over an MLflow tracking store."""

    def __init__(self, tracker_cfg: Any, location: str | None = None) -> None:
        self.location = resolve_tracking_uri(location or tracker_cfg.get("tracking_uri"))
        self._opened = None

    @property
    def client(self) -> Any:
        """The client, after failing fast on a server that is down, and never letting a
        mistyped sqlite path create an empty store just to report that it is empty."""
        if self._opened is None:
            uri = self.location
            if uri.startswith(("http://", "https://")):
                try:
                    check_reachable(uri)
                except ValueError as error:
                    raise StoreError(str(error)) from None
            elif uri.startswith("sqlite:///") and uri != "sqlite:///:memory:":
                path = sqlite_path(uri)
                if not path.is_file():
                    raise StoreError(
                        f"no MLflow store at {path} (set --tracking-uri or MLFLOW_TRACKING_URI)"
                    )
            self._opened = connect(uri)
        return self._opened

    def _run(self, run_id: str) -> Any:
        from mlflow.exceptions import MlflowException

        try:
            return self.client.get_run(run_id)
        except MlflowException:
            raise StoreError(f"no run {run_id!r} in this store") from None

    def check_run(self, run_id: str) -> None:
        self._run(run_id)

    def fetch(self, run_id: str, name: str, folder: Path) -> Path | None:
        from mlflow.exceptions import MlflowException

        try:
            return Path(self.client.download_artifacts(run_id, name, str(folder)))
        except (MlflowException, OSError):
            return None

    def log_metrics(self, run_id: str, values: dict[str, float]) -> None:
        import time

        from mlflow.entities import Metric

        now = int(time.time() * 1000)
        metrics = [Metric(key, value, now, 0) for key, value in values.items()]
        self._call(run_id, lambda: self.client.log_batch(run_id, metrics=metrics))

    def log_artifacts(self, run_id: str, path: Path, artifact_path: str) -> None:
        log = self.client.log_artifacts if Path(path).is_dir() else self.client.log_artifact
        self._call(run_id, lambda: log(run_id, str(path), artifact_path))

    def _call(self, run_id: str, request) -> None:
        from mlflow.exceptions import MlflowException

        try:
            request()
        except (MlflowException, OSError) as error:
            message = str(error).splitlines()[0]
            raise StoreError(f"could not log to run {run_id}: {message}") from None

    def browse_hint(self, experiment_id: str) -> str | None:
        return runs_table_link(self.location, experiment_id)

    def sweep_command(self, parent_id: str) -> str | None:
        """From the parent's params, the sweep's command-line overrides (gaitbench_plugins.mlflow
        .sweep); None for a run that is not a sweep's parent."""
        import shlex

        run = self._run(parent_id)
        if "gaitbench.sweep_dir" not in run.data.tags:
            return None
        overrides = [f"{key}={value}" for key, value in sorted(run.data.params.items())]
        return shlex.join(["python", "-m", "gaitbench", "--multirun", *overrides])

    def find_checkpoint(self, run_id: str, workdir: Path) -> Path | None:
        from mlflow.exceptions import MlflowException

        uri = self.location
        try:
            check_reachable(uri)
        except ValueError as error:
            raise StoreError(str(error)) from None
        database = sqlite_path(uri)
        if database is not None and not database.is_file():
            return None
        client = connect(uri)
        try:
            run = client.get_run(run_id)
        except MlflowException:
            return None
        local = run.data.tags.get(CHECKPOINT_TAG)
        if local and Path(local).is_file():
            return Path(local)
        names = {artifact.path for artifact in client.list_artifacts(run_id)}
        if schema.CHECKPOINT not in names:
            return None
        workdir.mkdir(parents=True, exist_ok=True)
        return Path(client.download_artifacts(run_id, schema.CHECKPOINT, str(workdir)))

    # --- a sweep -------------------------------------------------------------------------------

    def _evaluation_rows(self, run_id: str) -> list[dict]:
        with tempfile.TemporaryDirectory() as folder:
            path = self.fetch(run_id, schema.EVALUATIONS, Path(folder))
            if path is None:
                return []
            with open(path, newline="") as handle:
                return [schema.parse_row(row) for row in csv.DictReader(handle)]

    def _record(self, run: Any, light: bool = False) -> RunRecord:
        client = self.client
        run_id, tags, params = run.info.run_id, run.data.tags, run.data.params
        curves: dict[str, np.ndarray] = {}
        for key in () if light else schema.CURVES:
            steps, values = _history(client, run_id, key)
            keep = steps >= 1
            curve = np.full(int(steps.max()) if keep.any() else 0, np.nan)
            curve[steps[keep].astype(int) - 1] = values[keep]
            curves[key] = curve
        return RunRecord(
            run_id=run_id,
            optimizer=tags.get("optimizer", "?"),
            seed=tags.get("seed", params.get("seed", "?")),
            fitness=tags.get("fitness", "?"),
            sim=tags.get("sim", "?"),
            pop_size=params.get("optimizer.pop_size", "?"),
            generations=str(max((c.size for c in curves.values()), default=0)),
            commit=tags.get("git.commit", "?"),
            final=schema.canonical(dict(run.data.metrics)),
            curves=curves,
            anytime=(np.zeros(0), np.zeros(0))
            if light
            else _history(client, run_id, schema.ANYTIME),
            evaluations=[] if light else self._evaluation_rows(run_id),
            start_ms=run.info.start_time,
            end_ms=run.info.end_time,
            params=dict(params),
            tags=dict(tags),
            lineage=None if light else self._lineage(run_id),
        )

    def _lineage(self, run_id: str) -> Any:
        from gaitbench import lineage

        with tempfile.TemporaryDirectory() as folder:
            path = self.fetch(run_id, lineage.FILE, Path(folder))
            return lineage.read(path) if path is not None else None

    def _find(self, target: str) -> tuple[str, Any | None, list]:
        """(experiment id, run to log the report to, job runs) for a run id or an experiment."""
        from mlflow.exceptions import MlflowException

        client = self.client
        try:
            run = client.get_run(target)
        except MlflowException:
            run = None
        if run is not None:
            experiment = run.info.experiment_id
            children = _all_runs(client, experiment, f"tags.mlflow.parentRunId = '{target}'")
            if not children and "optimizer" not in run.data.tags:
                raise StoreError(f"run {target} has no child runs and is not a gaitbench job run")
            return experiment, run, children or [run]
        try:
            found = client.get_experiment_by_name(target)
        except MlflowException:
            found = None
        if found is None:
            raise StoreError(f"{target!r} is neither a run id nor an experiment name in this store")
        runs = _all_runs(client, found.experiment_id)
        top = [
            r
            for r in runs
            if "mlflow.parentRunId" not in r.data.tags and "optimizer" in r.data.tags
        ]
        if not top:
            parents = [r.info.run_id for r in runs if "gaitbench.sweep_dir" in r.data.tags]
            hint = f"; its sweeps' parent runs: {', '.join(parents)}" if parents else ""
            raise StoreError(f"experiment {target!r} has no top-level job runs to report{hint}")
        return found.experiment_id, None, top

    def sweep(self, target: str, light: bool = False) -> Sweep:
        """Only FINISHED job runs are read; the others are listed in ``skipped``. ``light``
        reads each run's final metrics, params and tags only (no curves, no artifacts): what
        a sweep's running summary needs, in one search."""
        experiment, parent, runs = self._find(target)
        finished = [r for r in runs if r.info.status == "FINISHED"]
        skipped = [(r.info.run_id, r.info.status) for r in runs if r.info.status != "FINISHED"]
        if not finished:
            raise StoreError(f"{target!r}: none of its {len(runs)} job runs has finished")
        if parent is not None and parent.info.run_id not in {r.info.run_id for r in runs}:
            seconds = span_seconds(
                [parent.info.start_time],
                [parent.info.end_time or max(r.info.end_time or 0 for r in runs)],
            )
        else:
            seconds = span_seconds(
                [r.info.start_time for r in runs], [r.info.end_time for r in runs]
            )
        return Sweep(
            target=target,
            location=self.location,
            experiment_id=experiment,
            parent_id=parent.info.run_id if parent is not None else None,
            runs=[self._record(r, light) for r in finished],
            skipped=skipped,
            sweep_seconds=seconds,
            experiment=self.client.get_experiment(experiment).name,
        )

    def sweep_of(self, folder: Path, light: bool = False) -> Sweep | None:
        """The children of the parent run whose id the sweep's start left in ``folder``
        (gaitbench_plugins.mlflow.sweep)."""
        marker = Path(folder) / PARENT_ID_FILE
        return self.sweep(marker.read_text().strip(), light) if marker.is_file() else None
