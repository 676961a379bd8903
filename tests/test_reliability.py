"""Bad input loses nothing; a killed run resumes to the very result it would have had."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from mlflow.tracking import MlflowClient


class TestBadInput:
    @pytest.mark.parametrize(
        "override,key",
        [
            ("optimizer.pop_size=0", "pop_size"),
            ("optimizer.generations=-1", "generations"),
            ("optimizer.mutation.rate=1.5", "rate"),
            ("sim.time_step=-0.001", "time_step"),
            ("sim.fall_height=0.5", "fall_height"),
        ],
    )
    def test_out_of_range_value_names_the_key(self, cli, tmp_path, store, override, key):
        """An out-of-range value exits 2 with a message naming the key, and creates no run."""
        out = cli([override, f"tracker.tracking_uri={store}"], tmp_path)
        assert out.returncode == 2, out.stderr[-2000:]
        assert key in out.stderr
        assert "Traceback" not in out.stderr
        assert not (tmp_path / "mlflow.db").exists()

    def test_unreachable_tracking_server_fails_fast(self, cli, tmp_path, quick):
        """An unreachable tracking URI is named in the error before anything is simulated."""
        started = time.monotonic()
        out = cli([*quick, "tracker.tracking_uri=http://127.0.0.1:9"], tmp_path)
        assert out.returncode == 2
        assert "http://127.0.0.1:9" in out.stderr
        assert "Traceback" not in out.stderr
        assert time.monotonic() - started < 60

    def test_unwritable_output_dir_is_named(self, cli, tmp_path, store, quick):
        """An output directory that cannot be created is a user error, not a traceback."""
        blocker = tmp_path / "a-file"
        blocker.write_text("not a directory")
        out = cli([*quick, f"output_dir={blocker}/run", f"tracker.tracking_uri={store}"], tmp_path)
        assert out.returncode == 2
        assert "output_dir" in out.stderr and str(blocker) in out.stderr
        assert "Traceback" not in out.stderr


@pytest.mark.slow
class TestResume:
    def test_killed_run_resumes_to_the_uninterrupted_result(self, cli, quick, tmp_path, store):
        """SIGKILL after generation 1, then resume: same best chromosome as a run never killed."""
        args = [*quick, "optimizer.generations=3", "sim.max_seconds=1.5", "seed=7"]
        whole = cli(
            [*args, f"output_dir={tmp_path}/whole", f"tracker.tracking_uri={store}"], tmp_path
        )
        assert whole.returncode == 0, whole.stderr[-3000:]

        out_dir = tmp_path / "killed"
        env = {k: v for k, v in os.environ.items() if not k.startswith("MLFLOW_")}
        process = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "gaitbench",
                *args,
                f"output_dir={out_dir}",
                f"tracker.tracking_uri={store}",
            ],
            cwd=tmp_path,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        checkpoint = out_dir / "checkpoint.pkl"
        deadline = time.monotonic() + 300
        while not checkpoint.exists() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        process.send_signal(signal.SIGKILL)
        process.wait()
        assert checkpoint.exists()
        assert not (out_dir / "best_chromosome.json").exists(), "the run finished before the kill"

        resumed = cli([f"resume={checkpoint}"], tmp_path)
        assert resumed.returncode == 0, resumed.stderr[-3000:]
        expected = json.loads((tmp_path / "whole" / "best_chromosome.json").read_text())
        got = json.loads((out_dir / "best_chromosome.json").read_text())
        assert got["genes"] == expected["genes"]
        assert got["fitness"] == expected["fitness"]

        client = MlflowClient(store)
        experiment = client.get_experiment_by_name("gaitbench").experiment_id
        runs = client.search_runs([experiment])
        assert len(runs) == 2, "resume continues the killed run instead of starting another"
        assert all(r.info.status == "FINISHED" for r in runs)
        for r in runs:
            steps = [m.step for m in client.get_metric_history(r.info.run_id, "best_fitness")]
            assert steps == [1, 2, 3]
