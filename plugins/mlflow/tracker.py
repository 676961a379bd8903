"""The MLflow tracker: one MLflow run per job, nested under one parent per Hydra multirun.

It is a plugin like any other: the run registers a tracker object whose methods
implement the lifecycle hooks. It only writes: the files it sends are the ones every run
writes (:mod:`gaitbench.results.artifacts`) and its end stage made (:mod:`gaitbench.finish`),
its metrics the run's summary with that stage's (``schema.summary_metrics``), the names it
logs them under are :mod:`gaitbench.results.schema`'s, and
:mod:`gaitbench_plugins.mlflow.store` reads them back. It talks to MLflow through
``MlflowClient`` with explicit run ids, so several runs in one process (tests, sequential
sweeps) never share hidden "active run" state.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gaitbench_plugins.mlflow.connection import (
    CHECKPOINT_TAG,
    OUTPUT_DIR_TAG,
    PARENT_ID_FILE,
    check_reachable,
    connect,
    open_store,
    resolve_tracking_uri,
)
from omegaconf import DictConfig, OmegaConf

from gaitbench import __version__, versions
from gaitbench.api import TrackerConfig
from gaitbench.hookspecs import TrackerUnavailable, hookimpl
from gaitbench.results import schema

#: The run's id in ``RunInfo.state``, and so in its checkpoint (a resumed run goes on in it).
STATE_RUN_ID = "mlflow_run_id"
#: The label of the run's id in the terminal summary.
SUMMARY_LABEL = "MLflow run"


@dataclass
class MlflowTrackerConfig(TrackerConfig):
    """Where runs go. ``tracking_uri: null`` means ``$MLFLOW_TRACKING_URI`` or ./mlflow.db.

    Which pictures a run draws is ``finish.*``: the core's end stage draws them, the tracker
    sends them."""

    plugin: str = "mlflow"
    tracking_uri: str | None = None
    #: The MLflow experiment the run (and a sweep's parent) goes to, created if absent.
    experiment: str = "gaitbench"
    #: The run's name in MLflow; null: ``<optimiser>-seed<seed>``.
    run_name: str | None = None


def flatten(cfg: dict, prefix: str = "") -> dict[str, str]:
    flat: dict[str, str] = {}
    for key, value in cfg.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = str(value)
    return flat


def _sweep_parent_id() -> str | None:
    """The parent run id the multirun callback left in the sweep directory, if any."""
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        hydra_cfg = HydraConfig.get()
    except (ImportError, ValueError):
        return None
    if hydra_cfg.mode != RunMode.MULTIRUN:
        return None
    marker = Path(hydra_cfg.sweep.dir) / PARENT_ID_FILE
    return marker.read_text().strip() if marker.is_file() else None


class MlflowTracker:
    """Logs params, per-generation metrics, per-evaluation rows and artifacts of one run."""

    def __init__(self, cfg: DictConfig) -> None:
        self.cfg = cfg
        self.uri = resolve_tracking_uri(cfg.tracking_uri)
        self.run_id: str | None = None
        #: The sweep's parent run, for a job of a multirun.
        self.parent_id: str | None = None
        #: Generations whose metrics a killed run already logged: not logged again on resume.
        self.logged_steps: set[int] = set()
        #: Why the store stopped answering, once it did: nothing more is sent to it.
        self.lost: str | None = None

    @hookimpl
    def gaitbench_run_start(self, run) -> None:
        from mlflow.utils.mlflow_tags import MLFLOW_PARENT_RUN_ID, MLFLOW_RUN_NAME

        check_reachable(self.uri)
        verbose = bool(run.cfg.sim.get("verbose", False))
        if STATE_RUN_ID in run.state:
            self.client = connect(self.uri, verbose)
            self.run_id = run.state[STATE_RUN_ID]
            resumed = self.client.get_run(self.run_id)
            if resumed.info.status == "FINISHED":
                raise ValueError(f"resume: MLflow run {self.run_id} has already FINISHED")
            self.parent_id = resumed.data.tags.get(MLFLOW_PARENT_RUN_ID)
            self.client.update_run(self.run_id, status="RUNNING")
            self.logged_steps = {
                metric.step
                for name in schema.stored_names(schema.BEST)
                for metric in self.client.get_metric_history(self.run_id, name)
            }
            run.tracked_as[SUMMARY_LABEL] = self.run_id
            return
        cfg = run.cfg
        tags = {
            "sim": cfg.sim.plugin,
            "gait": cfg.gait.plugin,
            "optimizer": cfg.optimizer.get("name", cfg.optimizer.plugin),
            "fitness": cfg.fitness.plugin,
            "problem": cfg.problem.name,
            "seed": str(run.seed),
            "gaitbench.version": __version__,
            "git.commit": run.versions.get(versions.COMMIT, "unknown"),
            **versions.as_tags(run.versions),
            CHECKPOINT_TAG: str(run.output_dir / schema.CHECKPOINT),
            OUTPUT_DIR_TAG: str(run.output_dir),
        }
        name = self.cfg.run_name or f"{tags['optimizer']}-seed{run.seed}"
        tags[MLFLOW_RUN_NAME] = name
        parent = _sweep_parent_id()
        if parent:
            tags[MLFLOW_PARENT_RUN_ID] = parent
            self.parent_id = parent
        client, experiment = open_store(self.uri, self.cfg.experiment, verbose)
        self.client = client
        self.run_id = client.create_run(experiment, tags=tags, run_name=name).info.run_id
        run.state[STATE_RUN_ID] = self.run_id
        run.tracked_as[SUMMARY_LABEL] = self.run_id
        self._log_params(OmegaConf.to_container(cfg, resolve=True))
        client.log_artifact(self.run_id, str(run.output_dir / schema.CONFIG))

    def _log_params(self, cfg: dict) -> None:
        """The few params a comparison needs (:func:`schema.run_params`); the whole config is
        the run's config.yaml."""
        from mlflow.entities import Param

        params = [Param(k, v[:6000]) for k, v in schema.run_params(flatten(cfg)).items()]
        self.client.log_batch(self.run_id, params=params)

    @hookimpl
    def gaitbench_generation_end(self, run, generation) -> None:
        from mlflow.entities import Metric

        now = int(time.time() * 1000)
        step = generation.generation
        metrics = [
            Metric(schema.metric_name(k), v, now, step)
            for k, v in generation.stats.items()
            if math.isfinite(v)
        ]
        metrics.append(
            Metric(
                schema.ANYTIME,
                generation.best_fitness,
                now,
                generation.evaluations_requested,
            )
        )
        if step not in self.logged_steps:
            self._send(lambda: self.client.log_batch(self.run_id, metrics=metrics), run, step)

    def _send(self, request, run, generation: int) -> None:
        """Make one request to the store; a store that stopped answering stops the run."""
        try:
            request()
        except Exception as error:  # noqa: BLE001 - MLflow raises many kinds; all mean "lost"
            self.lost = f"{type(error).__name__}: {error}".splitlines()[0][:160]
            raise TrackerUnavailable(
                f"the MLflow store {self.uri} stopped answering at generation {generation} "
                f"({self.lost}); the run stopped, its checkpoint up to generation "
                f"{generation - 1} is in {run.output_dir}; once the store is back: "
                f"python -m gaitbench resume={self.run_id} tracker.tracking_uri={self.uri}"
            ) from None

    @hookimpl
    def gaitbench_run_end(self, run, status, result) -> None:
        from mlflow.entities import Metric

        if self.run_id is None or self.lost is not None:
            return
        ended = status
        try:
            if result is not None:
                now = int(time.time() * 1000)
                summary = schema.summary_metrics(result)
                metrics = [Metric(k, v, now, 0) for k, v in summary.items()]
                self.client.log_batch(self.run_id, metrics=metrics)
            for path, folder in run.files.items():
                self.client.log_artifact(self.run_id, str(path), folder or None)
        except KeyboardInterrupt:
            ended = "KILLED"  # stopped while sending its files: not FINISHED without them
            raise
        finally:
            self.client.set_terminated(self.run_id, status=ended)


@hookimpl
def gaitbench_resolve_config(cfg) -> None:
    """The store as an absolute URI: a run resumed from elsewhere goes on in the same store."""
    if cfg.tracker.plugin == "mlflow":
        cfg.tracker.tracking_uri = resolve_tracking_uri(cfg.tracker.tracking_uri)


#: Where MLflow can keep runs: its own stores and SQLAlchemy's database dialects.
TRACKING_SCHEMES = ("file", "sqlite", "postgresql", "mysql", "mssql", "http", "https", "databricks")
#: SQLAlchemy ``dialect[+driver]`` -> (module to import, package that provides it); a bare dialect
#: means SQLAlchemy's default driver.
DATABASE_DRIVERS = {
    "postgresql": ("psycopg2", "psycopg2-binary"),
    "postgresql+psycopg2": ("psycopg2", "psycopg2-binary"),
    "postgresql+psycopg": ("psycopg", "psycopg[binary]"),
    "postgresql+pg8000": ("pg8000", "pg8000"),
    "mysql": ("MySQLdb", "mysqlclient"),
    "mysql+mysqldb": ("MySQLdb", "mysqlclient"),
    "mysql+pymysql": ("pymysql", "PyMySQL"),
    "mysql+mysqlconnector": ("mysql.connector", "mysql-connector-python"),
    "mssql": ("pyodbc", "pyodbc"),
    "mssql+pyodbc": ("pyodbc", "pyodbc"),
    "mssql+pymssql": ("pymssql", "pymssql"),
}


def check_tracker_config(tracker_cfg: Any) -> None:
    """Refuse a store MLflow cannot open before any run is created: an unknown scheme, or a
    database whose Python driver is not installed (naming the package), or no experiment name.
    Reachability is checked when the run starts (:func:`check_reachable`)."""
    import importlib.util
    import re

    if not tracker_cfg.experiment:
        raise ValueError("tracker.experiment='' is out of range; allowed: a non-empty name")
    uri = resolve_tracking_uri(tracker_cfg.tracking_uri)
    uri_shown = re.sub(r"(://[^:/@]+:)[^@]*@", r"\1***@", uri)  # no password on stderr
    scheme = uri.split("://", 1)[0] if "://" in uri else "file"
    dialect = scheme.split("+", 1)[0]
    if dialect not in TRACKING_SCHEMES:
        raise ValueError(
            f"tracker.tracking_uri={uri_shown!r}: unknown scheme {scheme!r}; allowed: "
            f"{', '.join(TRACKING_SCHEMES)} (or a local path)"
        )
    if dialect in ("postgresql", "mysql", "mssql"):
        if scheme not in DATABASE_DRIVERS:
            known = ", ".join(k for k in DATABASE_DRIVERS if k.startswith(dialect))
            raise ValueError(
                f"tracker.tracking_uri={uri_shown!r}: unknown driver; allowed: {known}"
            )
        module, package = DATABASE_DRIVERS[scheme]
        try:
            found = importlib.util.find_spec(module) is not None
        except ModuleNotFoundError:  # a dotted module whose parent package is absent
            found = False
        if not found:
            raise ValueError(
                f"tracker.tracking_uri={uri_shown!r} needs the database driver {module!r}, "
                f"which is not installed: pip install {package}"
            )


@hookimpl
def gaitbench_check_config(cfg: Any) -> None:
    """Check ``cfg.tracker`` when the MLflow tracker is selected."""
    if cfg.tracker.plugin == "mlflow":
        check_tracker_config(cfg.tracker)
