"""How gaitbench reaches an MLflow store: its URI made absolute, a quick reachability check,
a client with bounded HTTP retries, the experiment, and the tags and files that the tracker
writes and the store and the sweep read back. mlflow itself is imported only in the functions
that need it."""

from __future__ import annotations

import os
import urllib.error
import urllib.request
from pathlib import Path

#: The file in a sweep's folder holding its parent run's id, which every job nests under.
PARENT_ID_FILE = "mlflow_parent_run_id"
CHECKPOINT_TAG = "gaitbench.checkpoint"
OUTPUT_DIR_TAG = "gaitbench.output_dir"
#: MLflow's HTTP client retries for ~8 minutes by default. With these, a request to a server
#: that stopped answering fails within 3 attempts x 5 s + 1 s + 2 s of backoff (+ jitter):
#: under 20 s (docs/failures.md). Values set in the environment win.
HTTP_LIMITS = {
    "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "2",
    "MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR": "1",
    "MLFLOW_HTTP_REQUEST_TIMEOUT": "5",
    # No "Downloading artifacts" bar per file the store reads back (the sweep's summary).
    "MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR": "false",
}


def resolve_tracking_uri(uri: str | None) -> str:
    """An absolute URI: relative sqlite paths are resolved against the launch directory."""
    uri = uri or os.environ.get("MLFLOW_TRACKING_URI") or "sqlite:///mlflow.db"
    if uri.startswith("sqlite:///") and not uri.startswith("sqlite:////"):
        return "sqlite:///" + str(Path(uri[len("sqlite:///") :]).resolve())
    return uri


def check_reachable(uri: str) -> None:
    """Fail in seconds, naming the URI, rather than after MLflow's minutes of retries."""
    if uri.startswith(("http://", "https://")):
        try:
            urllib.request.urlopen(uri.rstrip("/") + "/health", timeout=5).close()
        except (urllib.error.URLError, OSError) as error:
            raise ValueError(f"tracker.tracking_uri={uri!r} is unreachable: {error}") from None
    elif uri.startswith("sqlite:///"):
        folder = Path(uri[len("sqlite:///") :]).parent
        if not os.access(folder, os.W_OK):
            raise ValueError(f"tracker.tracking_uri={uri!r}: folder {folder} is not writable")


def connect(uri: str, verbose: bool | None = None):
    """A client of the store at ``uri``. ``verbose`` (the ``sim.verbose`` of a run or a sweep,
    whose client is its process's first) says whether MLflow's INFO lines reach the terminal
    ("Creating initial MLflow database tables...", as a fresh store opens): they are MLflow's
    business, not the user's; its warnings always do. ``$MLFLOW_LOGGING_LEVEL`` wins."""
    import logging

    for name, value in HTTP_LIMITS.items():
        os.environ.setdefault(name, value)
    from mlflow.tracking import MlflowClient

    if verbose is not None and not os.environ.get("MLFLOW_LOGGING_LEVEL"):
        logging.getLogger("mlflow").setLevel(logging.INFO if verbose else logging.WARNING)
    return MlflowClient(tracking_uri=uri)


def sqlite_path(uri: str) -> Path | None:
    return Path(uri[len("sqlite:///") :]) if uri.startswith("sqlite:///") else None


def open_store(uri: str, experiment: str, verbose: bool | None = None):
    """A client of the store and the experiment's id, creating both if they do not exist.

    MLflow creates a sqlite store by running its schema migrations, which race when several
    jobs start on a fresh file (``table alembic_version already exists``) and leave it broken;
    so the first use of a sqlite store, and the experiment's creation, happen under a file
    lock beside it.
    """
    from filelock import FileLock

    database = sqlite_path(uri)
    if database is None:
        client = connect(uri, verbose)
        return client, experiment_id(client, experiment, uri)
    with FileLock(f"{database}.lock", timeout=300):
        client = connect(uri, verbose)
        return client, experiment_id(client, experiment, uri)


def experiment_id(client, name: str, uri: str) -> str:
    """The experiment's id, creating it (artifacts beside a sqlite store) if needed."""
    found = client.get_experiment_by_name(name)
    if found is not None:
        return found.experiment_id
    location = None
    database = sqlite_path(uri)
    if database is not None:
        location = (database.parent / "mlartifacts").as_uri()
    try:
        return client.create_experiment(name, artifact_location=location)
    except Exception:  # noqa: BLE001 - another job created it first (a tracking server)
        return client.get_experiment_by_name(name).experiment_id


def runs_table_link(uri: str, experiment: str, view: str | None = None) -> str:
    """Where the classic runs table of this experiment is in `mlflow ui`, opened on the saved
    ``view`` (a key of gaitbench_plugins.mlflow.sweep.answer_view) if one is given."""
    shared = f"?viewStateShareKey={view}" if view else ""
    return (
        f"Compare runs: mlflow ui --backend-store-uri {uri} --host 127.0.0.1 --port 5000\n"
        f"  then open http://127.0.0.1:5000/#/experiments/{experiment}/runs{shared}"
    )
