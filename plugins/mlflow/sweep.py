"""One parent MLflow run per Hydra multirun; each job nests under it (``_sweep_parent_id``).

The core's :class:`gaitbench.sweep.SweepCallback` calls these hooks; the parent's id goes into
the sweep folder, where every job reads it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from gaitbench_plugins.mlflow.tracker import (
    PARENT_ID_FILE,
    _client,
    check_reachable,
    open_store,
    resolve_tracking_uri,
    runs_table_link,
)

from gaitbench import __version__
from gaitbench.hookspecs import hookimpl


@hookimpl
def gaitbench_sweep_start(config: Any) -> None:
    """Create the parent run and print its id (the README and the tests read that line)."""
    if config.tracker.plugin != "mlflow":
        return
    uri = resolve_tracking_uri(config.tracker.tracking_uri)
    check_reachable(uri)
    client, experiment = open_store(uri, config.tracker.experiment)
    sweep_dir = Path(config.hydra.sweep.dir)
    sweep_dir.mkdir(parents=True, exist_ok=True)
    name = f"sweep-{sweep_dir.name}"
    parent = client.create_run(
        experiment,
        run_name=name,
        tags={
            "gaitbench.sweep_dir": str(sweep_dir.resolve()),
            "gaitbench.version": __version__,
        },
    )
    (sweep_dir / PARENT_ID_FILE).write_text(parent.info.run_id)
    print(f"MLflow parent run {parent.info.run_id} ({uri})")


@hookimpl
def gaitbench_sweep_end(config: Any) -> None:
    """End the parent run: FAILED if any job did not finish (or there was none)."""
    marker = Path(config.hydra.sweep.dir) / PARENT_ID_FILE
    if config.tracker.plugin != "mlflow" or not marker.is_file():
        return
    uri = resolve_tracking_uri(config.tracker.tracking_uri)
    client = _client(uri)
    parent_id = marker.read_text().strip()
    parent = client.get_run(parent_id)
    children = client.search_runs(
        [parent.info.experiment_id], f"tags.mlflow.parentRunId = '{parent_id}'"
    )
    failed = any(child.info.status != "FINISHED" for child in children)
    client.set_terminated(parent_id, status="FAILED" if failed or not children else "FINISHED")
    print(runs_table_link(uri, parent.info.experiment_id))
