"""One parent MLflow run per Hydra multirun; each job nests under it (``_sweep_parent_id``).

The core's :class:`gaitbench.sweep.SweepCallback` calls these hooks; the parent's id goes into
the sweep folder, where every job (and the store's ``sweep_of``) reads it. The parent carries
the sweep's answer: its overrides as params, ``summary/<optimiser>/...`` metrics and a
description (``mlflow.note.content``) with the verdict of :mod:`gaitbench.analysis.headline`,
as the core hands it out (``gaitbench_sweep_summary``) after jobs finish and for the last time
when the sweep ends (:func:`publish`). The address printed at the end opens the sweep's own
view of the runs table (:func:`answer_view`).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from gaitbench_plugins.mlflow.connection import (
    PARENT_ID_FILE,
    check_reachable,
    connect,
    open_store,
    resolve_tracking_uri,
    runs_table_link,
)

from gaitbench import __version__, versions
from gaitbench.hookspecs import hookimpl
from gaitbench.results import schema

NOTE_TAG = "mlflow.note.content"
WINNER_TAG = "gaitbench.winner"
#: The value the summary metrics and the winner rank by (gaitbench.analysis.ranking).
RANKED_BY_TAG = "gaitbench.ranked_by"
#: MLflow's longest tag value (characters); a longer verdict is cut there.
NOTE_LIMIT = 8000
#: An MLflow saved view of the runs table is an experiment tag of this prefix and a key, opened
#: by the address's ``viewStateShareKey=<key>`` (MLflow 3's "Share" button stores the same).
VIEW_TAG_PREFIX = "mlflow.sharedViewState."
#: The runs table's columns in a sweep's view: the value ranked by goes first.
VIEW_METRICS = (schema.TRUE_FITNESS, schema.TRUE_SURVIVAL, schema.FINAL_BEST, schema.REACHED_GOAL)
VIEW_PARAMS = ("optimizer.name", "seed")


def sweep_params(config: Any) -> dict[str, str]:
    """The sweep's command-line overrides (``optimizer=ga2,ga4``) as params."""
    params = {}
    for override in config.hydra.overrides.task:
        key, _, value = override.lstrip("+~").partition("=")
        params[key] = value[:6000]
    return params


def publish(client: Any, parent_id: str, summary: Any, final: bool) -> None:
    """Log the sweep's summary (a :class:`gaitbench.sweep.SweepSummary`, computed by the core)
    on its parent run: its metrics, the verdict as the run's description, the winner and the
    value ranked by; at the end (``final``) the parent's name carries the verdict too."""
    from mlflow.entities import Metric, RunTag

    answer, done = summary.answer, summary.finished
    state = (
        f"Final: the sweep ended with {done} finished jobs"
        if final
        else f"Updated after {done} finished jobs; final when the sweep ends"
    )
    if summary.unfinished:
        state += f" ({summary.unfinished} did not finish)"
    note = (
        f"{answer.sentence}\n\n{state}. Full report: `python -m gaitbench report {parent_id}`."
        f"\n\n{answer.verdict}"
    )
    now = int(time.time() * 1000)
    metrics = [Metric(key, value, now, done) for key, value in answer.metrics.items()]
    tags = [
        RunTag(NOTE_TAG, note[:NOTE_LIMIT]),
        RunTag(WINNER_TAG, answer.winner or "none detectable"),
        RunTag(RANKED_BY_TAG, answer.key),
    ]
    if final:
        name = client.get_run(parent_id).info.run_name.split(": ")[0]
        said = f"{answer.winner} wins" if answer.winner else "no winner detectable"
        tags.append(RunTag("mlflow.runName", f"{name}: {said} on {answer.problem}"))
    client.log_batch(parent_id, metrics=metrics, tags=tags)


def _parent_id(config: Any) -> str | None:
    """The sweep's parent run, if the MLflow tracker opened one for it."""
    marker = Path(config.hydra.sweep.dir) / PARENT_ID_FILE
    if config.tracker.plugin != "mlflow" or not marker.is_file():
        return None
    return marker.read_text().strip()


def answer_view(parent_id: str, name: str, ranked_by: str) -> str:
    """The sweep's view of the runs table, as MLflow stores a saved view: only its jobs,
    grouped by optimiser (the group rows average each column over seeds), best first by
    ``ranked_by``, with the result columns shown. Column widths are not part of a view."""
    metrics = [ranked_by, *(key for key in VIEW_METRICS if key != ranked_by)]
    state = {
        "searchFilter": f"tags.mlflow.parentRunId = '{parent_id}'",
        "orderByKey": f"metrics.`{ranked_by}`",
        "orderByAsc": False,
        "selectedColumns": [f"metrics.`{key}`" for key in metrics]
        + [f"params.`{key}`" for key in VIEW_PARAMS],
        "groupBy": {
            "aggregateFunction": "average",
            "groupByKeys": [{"mode": "param", "groupByData": "optimizer.name"}],
        },
    }
    now = int(time.time() * 1000)
    envelope = {"name": f"{name} by optimiser", "createdAt": now, "updatedAt": now}
    return json.dumps({**envelope, "state": json.dumps(state)})


@hookimpl
def gaitbench_sweep_start(config: Any) -> None:
    """Create the parent run and print its id (the README and the tests read that line)."""
    if config.tracker.plugin != "mlflow":
        return
    uri = resolve_tracking_uri(config.tracker.tracking_uri)
    check_reachable(uri)
    verbose = bool(config.sim.get("verbose", False))
    client, experiment = open_store(uri, config.tracker.experiment, verbose)
    sweep_dir = Path(config.hydra.sweep.dir)
    sweep_dir.mkdir(parents=True, exist_ok=True)
    name = f"sweep-{sweep_dir.name}"
    parent = client.create_run(
        experiment,
        run_name=name,
        tags={
            "gaitbench.sweep_dir": str(sweep_dir.resolve()),
            "gaitbench.version": __version__,
            **versions.as_tags(versions.of_run()),
        },
    )
    from mlflow.entities import Param

    params = [Param(key, value) for key, value in sweep_params(config).items()]
    client.log_batch(parent.info.run_id, params=params)
    (sweep_dir / PARENT_ID_FILE).write_text(parent.info.run_id)
    print(f"MLflow parent run {parent.info.run_id} ({uri})")


@hookimpl
def gaitbench_sweep_summary(config: Any, summary: Any, final: bool) -> None:
    """Show the sweep's answer on its parent run."""
    parent_id = _parent_id(config)
    if parent_id is not None:
        publish(
            connect(resolve_tracking_uri(config.tracker.tracking_uri)), parent_id, summary, final
        )


@hookimpl
def gaitbench_sweep_end(config: Any, stopped: str | None) -> None:
    """End the parent run: ``stopped`` if a job stopped the sweep short, else FAILED if any job
    did not finish (or there was none); its view ranks by the value its summary did."""
    parent_id = _parent_id(config)
    if parent_id is None:
        return
    uri = resolve_tracking_uri(config.tracker.tracking_uri)
    client = connect(uri)
    parent = client.get_run(parent_id)
    children = client.search_runs(
        [parent.info.experiment_id], f"tags.mlflow.parentRunId = '{parent_id}'"
    )
    failed = any(child.info.status != "FINISHED" for child in children)
    status = stopped or ("FAILED" if failed or not children else "FINISHED")
    client.set_terminated(parent_id, status=status)
    ranked_by = parent.data.tags.get(RANKED_BY_TAG, schema.TRUE_FITNESS)
    view = answer_view(parent_id, parent.info.run_name.split(": ")[0], ranked_by)
    client.set_experiment_tag(parent.info.experiment_id, VIEW_TAG_PREFIX + parent_id, view)
    print(runs_table_link(uri, parent.info.experiment_id, view=parent_id))
