"""One parent MLflow run per Hydra multirun; each job nests under it (``_sweep_parent_id``).

The core's :class:`gaitbench.sweep.SweepCallback` calls these hooks; the parent's id goes into
the sweep folder, where every job reads it. The parent carries the sweep's answer: its
overrides as params, ``summary/<optimiser>/...`` metrics and a description
(``mlflow.note.content``) with the verdict of :mod:`gaitbench.analysis.headline`, published
again as each job finishes (:func:`publish`) and for the last time when the sweep ends. The
address printed at the end opens the sweep's own view of the runs table (:func:`answer_view`).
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


def publish(client: Any, uri: str, parent_id: str, final: bool = False) -> Any:
    """Log the sweep's summary metrics and verdict on its parent run, from the jobs finished so
    far: from their final metrics alone while the sweep runs, with the benchmark section's
    full verdict at its end (``final``); ranked as the report ranks (the headline reads the
    one value of gaitbench.analysis.ranking); returns the answer, a
    :class:`gaitbench.analysis.headline.Headline` (None while no job has finished). At the
    end the parent's name carries the verdict."""
    from gaitbench_plugins.mlflow.store import MlflowRunStore
    from mlflow.entities import Metric, RunTag

    from gaitbench.analysis.benchmark_analysis import analyse
    from gaitbench.analysis.data import ReportData
    from gaitbench.analysis.headline import headline
    from gaitbench.results.store import StoreError

    try:
        data = ReportData.of(MlflowRunStore({}, uri).sweep(parent_id, light=not final))
    except StoreError:
        return None
    answer = headline(data, analyse(data) if final else None)
    done = len(data.runs)
    state = (
        f"Final: the sweep ended with {done} finished jobs"
        if final
        else f"Updated after {done} finished jobs; final when the sweep ends"
    )
    if data.skipped:
        state += f" ({len(data.skipped)} did not finish)"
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
    return answer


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
def gaitbench_sweep_end(config: Any, stopped: str | None) -> None:
    """End the parent run: ``stopped`` if a job stopped the sweep short, else FAILED if any job
    did not finish (or there was none)."""
    marker = Path(config.hydra.sweep.dir) / PARENT_ID_FILE
    if config.tracker.plugin != "mlflow" or not marker.is_file():
        return
    uri = resolve_tracking_uri(config.tracker.tracking_uri)
    client = connect(uri)
    parent_id = marker.read_text().strip()
    parent = client.get_run(parent_id)
    children = client.search_runs(
        [parent.info.experiment_id], f"tags.mlflow.parentRunId = '{parent_id}'"
    )
    failed = any(child.info.status != "FINISHED" for child in children)
    status = stopped or ("FAILED" if failed or not children else "FINISHED")
    ranked_by = schema.TRUE_FITNESS
    try:
        answer = publish(client, uri, parent_id, final=True)
        if answer is not None:
            from rich.console import Console

            from gaitbench.analysis.headline import answer_table

            ranked_by = answer.key
            Console().print(answer_table(answer))
            print(answer.sentence.replace("**", ""))
    finally:  # the parent never stays RUNNING, even if its summary cannot be written
        client.set_terminated(parent_id, status=status)
    view = answer_view(parent_id, parent.info.run_name.split(": ")[0], ranked_by)
    client.set_experiment_tag(parent.info.experiment_id, VIEW_TAG_PREFIX + parent_id, view)
    print(runs_table_link(uri, parent.info.experiment_id, view=parent_id))
