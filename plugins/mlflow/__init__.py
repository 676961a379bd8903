"""Built-in plugin: MLflow as tracker (a pure writer, :mod:`.tracker`), as run store (the
reader, :mod:`.store`) and as the parent run of every multirun (:mod:`.sweep`).

Light at import: mlflow itself is imported only when a run, a store or a sweep needs it.
"""

from __future__ import annotations

from gaitbench_plugins.mlflow.store import MlflowRunStore
from gaitbench_plugins.mlflow.sweep import (
    gaitbench_sweep_end,
    gaitbench_sweep_start,
    gaitbench_sweep_summary,
)
from gaitbench_plugins.mlflow.tracker import (
    MlflowTracker,
    MlflowTrackerConfig,
    gaitbench_check_config,
    gaitbench_resolve_config,
)

from gaitbench.hookspecs import hookimpl

__all__ = [
    "gaitbench_check_config",
    "gaitbench_resolve_config",
    "gaitbench_sweep_end",
    "gaitbench_sweep_start",
    "gaitbench_sweep_summary",
]


@hookimpl
def gaitbench_register_trackers(register) -> None:
    register("mlflow", MlflowTracker)


@hookimpl
def gaitbench_register_run_stores(register) -> None:
    register("mlflow", MlflowRunStore)


@hookimpl
def gaitbench_register_configs(register) -> None:
    register("tracker", "mlflow_schema", MlflowTrackerConfig)
