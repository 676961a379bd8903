"""The one way the sweep benchmarks launch a multirun: a fresh store and config folder in
``folder``, no inherited MLflow URI, timed from outside; a failure ends the script."""

import os
import subprocess
import sys
import time
from pathlib import Path


def timed_multirun(python: str, overrides: list[str], folder: Path) -> tuple[float, object, list]:
    """Run ``python -m gaitbench --multirun <overrides>`` into ``folder``'s own sqlite store;
    (wall seconds, an MlflowClient on that store, every run of the sweep)."""
    from mlflow.tracking import MlflowClient

    store = f"sqlite:///{folder}/mlflow.db"
    args = [
        python,
        "-m",
        "gaitbench",
        "--multirun",
        *overrides,
        f"tracker.tracking_uri={store}",
        f"hydra.sweep.dir={folder}/sweep",
    ]
    env = {**os.environ, "GAITBENCH_CONFIG_DIR": str(folder / "config")}
    env.pop("MLFLOW_TRACKING_URI", None)
    started = time.perf_counter()
    done = subprocess.run(args, cwd=folder, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        sys.exit(f"{' '.join(args)} failed:\n{done.stderr[-2000:]}")
    client = MlflowClient(store)
    runs = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    return wall, client, runs
