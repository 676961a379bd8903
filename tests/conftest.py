"""Shared helpers: run the real CLI in a subprocess, with a private MLflow store."""

import os

# One BLAS thread, as the CLI sets: two cores shared by threads made CMA-ES ~100x slower.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import subprocess
import sys
from pathlib import Path

import pytest

#: Overrides that make a whole run take seconds: a tiny population, short episodes, one process.
QUICK = [
    "optimizer.pop_size=4",
    "optimizer.generations=2",
    "sim.max_seconds=1.0",
    "evaluator=serial",
]


def run_cli(args, cwd: Path, timeout: float = 300, env: dict | None = None):
    """``python -m gaitbench *args`` in ``cwd``; returns the CompletedProcess."""
    environment = {**os.environ, **(env or {})}
    environment.pop("MLFLOW_TRACKING_URI", None)
    environment.pop("MLFLOW_RUN_ID", None)
    return subprocess.run(
        [sys.executable, "-m", "gaitbench", *args],
        cwd=cwd,
        env=environment,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture(scope="session", autouse=True)
def signing_key_dir(tmp_path_factory) -> Path:
    """The checkpoint signing key of this test session's "user", never the real user's."""
    folder = tmp_path_factory.mktemp("gaitbench-config")
    os.environ["GAITBENCH_CONFIG_DIR"] = str(folder)
    return folder


@pytest.fixture
def cli():
    """The CLI runner, as a fixture (test modules are not importable from each other)."""
    return run_cli


@pytest.fixture
def quick() -> list[str]:
    """Overrides for a run of seconds."""
    return list(QUICK)


@pytest.fixture
def store(tmp_path) -> str:
    """A fresh sqlite MLflow tracking URI in this test's directory."""
    return f"sqlite:///{tmp_path}/mlflow.db"
