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


def count_back(uri: str) -> tuple[int, int, int]:
    """(runs, params, metric points) in the store, read back through the MLflow client."""
    client = MlflowClient(uri)
    experiment = client.get_experiment_by_name("gaitbench").experiment_id
    runs = client.search_runs([experiment])
    params = sum(len(r.data.params) for r in runs)
    points = sum(
        len(client.get_metric_history(r.info.run_id, key)) for r in runs for key in r.data.metrics
    )
    return len(runs), params, points


@pytest.mark.slow
class TestConcurrentRuns:
    def test_four_parallel_jobs_share_one_sqlite_store(self, cli, quick, tmp_path, store):
        """Four jobs at once (joblib launcher) lose no run, param or metric, and never lock."""
        out = cli(
            [
                "--multirun",
                "hydra/launcher=joblib",
                "hydra.launcher.n_jobs=4",
                "seed=0,1,2,3",
                *quick,
                f"tracker.tracking_uri={store}",
                f"hydra.sweep.dir={tmp_path}/sweep",
            ],
            tmp_path,
            timeout=900,
        )
        assert out.returncode == 0, out.stderr[-3000:]
        assert "database is locked" not in out.stderr
        runs, params, points = count_back(store)
        client = MlflowClient(store)
        experiment = client.get_experiment_by_name("gaitbench").experiment_id
        children = [
            r for r in client.search_runs([experiment]) if "mlflow.parentRunId" in r.data.tags
        ]
        assert runs == 5 and len(children) == 4
        per_child_params = {len(c.data.params) for c in children}
        assert len(per_child_params) == 1
        # 9 per-generation metrics x 2 generations + best_fitness_by_evaluations x 2 + 8 finals
        assert {len(c.data.metrics) for c in children} == {18}
        assert points == 4 * (9 * 2 + 2 + 8)

    def test_run_logs_to_a_real_tracking_server(self, cli, quick, tmp_path):
        """Team use: a job logs over HTTP to `mlflow server` on localhost, and reads back whole."""
        import socket

        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            port = probe.getsockname()[1]
        server = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "mlflow",
                "server",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--backend-store-uri",
                f"sqlite:///{tmp_path}/server.db",
                "--default-artifact-root",
                str(tmp_path / "server-artifacts"),
                "--workers",
                "1",
            ],
            cwd=tmp_path,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        uri = f"http://127.0.0.1:{port}"
        try:
            import urllib.request

            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                try:
                    urllib.request.urlopen(f"{uri}/health", timeout=2).close()
                    break
                except OSError:
                    time.sleep(0.5)
            out = cli(
                [*quick, f"tracker.tracking_uri={uri}", f"output_dir={tmp_path}/out"], tmp_path
            )
            assert out.returncode == 0, out.stderr[-3000:]
            runs, params, points = count_back(uri)
            assert runs == 1 and params > 50 and points == 9 * 2 + 2 + 8
            client = MlflowClient(uri)
            (run,) = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
            assert run.info.status == "FINISHED"
            assert "evaluations.csv" in {a.path for a in client.list_artifacts(run.info.run_id)}
        finally:
            server.terminate()
            server.wait(timeout=30)


class TestBadChromosomeFiles:
    @pytest.mark.parametrize("problem", ["short", "nan", "missing"])
    def test_bad_reference_file_is_named(self, cli, tmp_path, store, problem):
        """A reference chromosome file of the wrong length, with NaN, or absent: exit 2, named."""
        from gaitbench import plugins
        from gaitbench.config import compose

        cfg = compose([])
        gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
        names, values = list(gait.layout.names), [float(v) for v in gait.reference()]
        if problem == "short":
            names, values = names[:-1], values[:-1]
        elif problem == "nan":
            values[3] = float("nan")
        path = tmp_path / "reference.json"
        if problem != "missing":
            path.write_text(json.dumps({"names": names, "values": values}))
        out = cli([f"gait.reference={path}", f"tracker.tracking_uri={store}"], tmp_path)
        assert out.returncode == 2, out.stderr[-2000:]
        assert str(path) in out.stderr or "reference" in out.stderr
        assert "Traceback" not in out.stderr
        assert not (tmp_path / "mlflow.db").exists()
