"""optimizer=optuna_tpe through the real CLI, on a tiny real Drake run."""

import os
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_tiny_drake_run_through_the_cli(tmp_path, gaitbench_key_dir):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "gaitbench",
            "optimizer=optuna_tpe",
            "optimizer.pop_size=4",
            "budget.evaluations=8",
            "sim.max_seconds=1.0",
            "evaluator=serial",
            f"tracker.tracking_uri=sqlite:///{tmp_path}/mlflow.db",
            f"output_dir={tmp_path}/out",
        ],
        cwd=tmp_path,
        env={**os.environ, "GAITBENCH_CONFIG_DIR": str(gaitbench_key_dir)},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert (tmp_path / "out" / "checkpoint.pkl").is_file()
    assert (tmp_path / "out" / "best_chromosome.json").is_file()
