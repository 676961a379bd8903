"""Bad input loses nothing; a killed run resumes to the very result it would have had."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from gaitbench.results import schema


class TestBadInput:
    @pytest.mark.parametrize(
        "override",
        [
            "optimizer.pop_size=0",
            "optimizer.generations=-1",
            "optimizer.mutation.rate=1.5",
            "sim.time_step=-0.001",
            "sim.fall_height=0.5",
        ],
    )
    def test_out_of_range_value_names_the_key(self, cli_here, tmp_path, unopened_store, override):
        """An out-of-range value exits 2 with one line naming the whole key, the value and
        what is allowed, and creates no run."""
        out = cli_here([override, f"tracker.tracking_uri={unopened_store}"], tmp_path)
        assert out.returncode == 2, out.stderr[-2000:]
        (line,) = out.stderr.strip().splitlines()
        key, value = override.split("=")
        assert line.startswith("gaitbench: error: ") and key in line and value in line
        assert "allowed" in line or "must be" in line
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


def start_cli(args, cwd: Path, **kwargs) -> subprocess.Popen:
    """``python -m gaitbench *args`` started in the background, as a user would in a shell."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("MLFLOW_")}
    return subprocess.Popen(
        [sys.executable, "-m", "gaitbench", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def wait_for(condition, timeout: float = 300, what: str = "") -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


def runs_of(uri: str) -> list:
    client = MlflowClient(uri)
    experiment = client.get_experiment_by_name("gaitbench").experiment_id
    return client.search_runs([experiment])


def steps_of(uri: str, run_id: str, key: str = schema.BEST) -> list[int]:
    return [m.step for m in MlflowClient(uri).get_metric_history(run_id, key)]


@pytest.mark.slow
class TestResume:
    def test_killed_run_resumes_by_run_id_from_another_directory(self, cli, quick, tmp_path, store):
        """kill -9 after generation 1, then ``resume=<run id>`` elsewhere: the same best
        chromosome as a run never killed, one MLflow run FINISHED, every step logged once."""
        args = [*quick, "optimizer.generations=3", "sim.max_seconds=1.5", "seed=7"]
        whole = cli(
            [*args, f"output_dir={tmp_path}/whole", f"tracker.tracking_uri={store}"], tmp_path
        )
        assert whole.returncode == 0, whole.stderr[-3000:]

        out_dir = tmp_path / "killed"
        process = start_cli(
            [*args, f"output_dir={out_dir}", f"tracker.tracking_uri={store}"], tmp_path
        )
        checkpoint = out_dir / "checkpoint.pkl"
        wait_for(lambda: checkpoint.exists() or process.poll() is not None, what="a checkpoint")
        process.send_signal(signal.SIGKILL)
        process.communicate()
        assert checkpoint.exists()
        assert not (out_dir / "best_chromosome.json").exists(), "the run finished before the kill"
        (killed,) = [
            r for r in runs_of(store) if r.data.tags["gaitbench.output_dir"] == str(out_dir)
        ]
        assert killed.info.status == "RUNNING"

        elsewhere = tmp_path / "elsewhere"
        elsewhere.mkdir()
        resumed = cli([f"resume={killed.info.run_id}", f"tracker.tracking_uri={store}"], elsewhere)
        assert resumed.returncode == 0, resumed.stderr[-3000:]
        expected = json.loads((tmp_path / "whole" / "best_chromosome.json").read_text())
        got = json.loads((out_dir / "best_chromosome.json").read_text())
        assert got["genes"] == expected["genes"]
        assert got["fitness"] == expected["fitness"]

        runs = runs_of(store)
        assert len(runs) == 2, "resume continues the killed run instead of starting another"
        assert all(r.info.status == "FINISHED" for r in runs)
        for r in runs:
            assert steps_of(store, r.info.run_id) == [1, 2, 3]
        assert not (elsewhere / "mlflow.db").exists()

    def test_resume_of_a_run_interrupted_after_logging_never_logs_a_step_twice(
        self, quick, tmp_path, store
    ):
        """Stopped between a generation's metrics and its checkpoint (the window a kill can
        hit), the resumed run redoes that generation but logs it once."""
        from gaitbench.config import compose
        from gaitbench.hookspecs import hookimpl
        from gaitbench.run import run

        class StopAfterLogging:
            @hookimpl(trylast=True)  # after the tracker has logged the generation
            def gaitbench_generation_end(self, run, generation):
                if generation.generation == 2:
                    raise KeyboardInterrupt

        overrides = [*quick, "optimizer.generations=3", f"tracker.tracking_uri={store}"]
        cfg = compose([*overrides, f"output_dir={tmp_path}/run"])
        with pytest.raises(KeyboardInterrupt):
            run(cfg, extra_plugins=[StopAfterLogging()])
        (interrupted,) = runs_of(store)
        assert interrupted.info.status == "KILLED"
        assert steps_of(store, interrupted.info.run_id) == [1, 2]

        result = run(
            compose([f"resume={interrupted.info.run_id}", f"tracker.tracking_uri={store}"])
        )
        whole = run(compose([*overrides, f"output_dir={tmp_path}/whole"]))
        assert result.best_chromosome.tobytes() == whole.best_chromosome.tobytes()
        assert steps_of(store, interrupted.info.run_id) == [1, 2, 3]
        rows = (tmp_path / "run" / "evaluations.csv").read_text().splitlines()
        assert len(rows) == 1 + 3 * 4
        assert MlflowClient(store).get_run(interrupted.info.run_id).info.status == "FINISHED"

    def test_finished_run_is_not_resumed(self, cli, quick, tmp_path, store):
        first = cli(
            [*quick, f"output_dir={tmp_path}/run", f"tracker.tracking_uri={store}"], tmp_path
        )
        assert first.returncode == 0, first.stderr[-3000:]
        (finished,) = runs_of(store)
        again = cli([f"resume={finished.info.run_id}", f"tracker.tracking_uri={store}"], tmp_path)
        assert again.returncode == 2
        assert "already FINISHED" in again.stderr and "Traceback" not in again.stderr
        assert steps_of(store, finished.info.run_id) == [1, 2]

    def test_a_run_never_writes_over_another_runs_folder(self, cli, quick, tmp_path, store):
        args = [*quick, f"output_dir={tmp_path}/run", f"tracker.tracking_uri={store}"]
        assert cli(args, tmp_path).returncode == 0
        again = cli(args, tmp_path)
        assert again.returncode == 2
        assert "already holds a run's checkpoint" in again.stderr
        assert "Traceback" not in again.stderr
        assert len(runs_of(store)) == 1

    @pytest.mark.parametrize("content", [b"", b"gaitbench-checkpoint 1 abc", "half"])
    def test_broken_checkpoint_is_one_line(self, cli, quick, tmp_path, store, content):
        args = [*quick, f"output_dir={tmp_path}/run", f"tracker.tracking_uri={store}"]
        assert cli(args, tmp_path).returncode == 0
        path = tmp_path / "run" / "checkpoint.pkl"
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2] if content == "half" else content)
        out = cli([f"resume={path}"], tmp_path)
        assert out.returncode == 2, out.stderr[-2000:]
        assert str(path) in out.stderr and "Traceback" not in out.stderr
        assert len(out.stderr.strip().splitlines()) == 1, out.stderr


class CreatesFile:
    """A pickle that creates a file when loaded: what someone with write access to a shared
    artifact store could plant as a run's checkpoint."""

    def __init__(self, target: str) -> None:
        self.target = target

    def __reduce__(self):
        return (os.mknod, (self.target,))


@pytest.mark.slow
class TestTamperedCheckpoint:
    @pytest.mark.parametrize("where", ["local file", "store artifact"])
    def test_planted_pickle_is_refused_by_resume(self, cli, quick, tmp_path, store, where):
        """A malicious ``checkpoint.pkl`` in a real store is refused by ``resume=<run id>``,
        and the file it would create is never created."""
        import pickle

        out_dir = tmp_path / "run"
        process = start_cli(
            [
                *quick,
                "optimizer.generations=50",
                f"output_dir={out_dir}",
                f"tracker.tracking_uri={store}",
            ],
            tmp_path,
        )
        wait_for(lambda: (out_dir / "checkpoint.pkl").exists(), what="a checkpoint")
        process.send_signal(signal.SIGINT)  # an interrupted run logs its checkpoint to the store
        process.communicate(timeout=120)
        (interrupted,) = runs_of(store)
        client = MlflowClient(store)
        assert "checkpoint.pkl" in {a.path for a in client.list_artifacts(interrupted.info.run_id)}

        marker = tmp_path / "pwned"
        planted = tmp_path / "planted" / "checkpoint.pkl"
        planted.parent.mkdir()
        planted.write_bytes(pickle.dumps(CreatesFile(str(marker))))
        if where == "local file":
            (out_dir / "checkpoint.pkl").write_bytes(planted.read_bytes())
        else:
            (out_dir / "checkpoint.pkl").unlink()
            client.log_artifact(interrupted.info.run_id, str(planted))
        elsewhere = tmp_path / "elsewhere"
        elsewhere.mkdir()
        out = cli([f"resume={interrupted.info.run_id}", f"tracker.tracking_uri={store}"], elsewhere)
        assert out.returncode == 2, out.stderr[-3000:]
        assert "unsigned pickle" in out.stderr and "Traceback" not in out.stderr
        assert not marker.exists()
        assert client.get_run(interrupted.info.run_id).info.status == "KILLED"


def count_back(uri: str) -> tuple[int, int, int]:
    """(runs, and the params and metric points of the job runs) in the store, read back through
    the MLflow client; a sweep's parent run counts as a run, its summary (as many points as
    updates, which depend on the order jobs finish in) is not counted."""
    client = MlflowClient(uri)
    experiment = client.get_experiment_by_name("gaitbench").experiment_id
    runs = client.search_runs([experiment])
    jobs = [r for r in runs if "optimizer" in r.data.tags]
    params = sum(len(r.data.params) for r in jobs)
    points = sum(
        len(client.get_metric_history(r.info.run_id, key)) for r in jobs for key in r.data.metrics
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
        # 10 per-generation metrics (worlds survived among them) x 2 generations +
        # fitness/best_by_evaluations x 2 + 9 finals + 6 of the true value (Drake's default
        # sim.final_time_step)
        assert {len(c.data.metrics) for c in children} == {10 + 1 + 9 + 6}
        assert points == 4 * (10 * 2 + 2 + 9 + 6)

    def test_four_runs_started_together_in_one_directory(self, quick, tmp_path):
        """Four runs at once into one fresh store (./mlflow.db): all FINISHED, each with its own
        folder, config, checkpoint and complete metrics; the store works afterwards."""
        seeds = [11, 12, 13, 14]
        processes = [start_cli([*quick, f"seed={seed}"], tmp_path) for seed in seeds]
        for process in processes:
            _, stderr = process.communicate(timeout=600)
            assert process.returncode == 0, stderr[-3000:]
        store = f"sqlite:///{tmp_path}/mlflow.db"
        runs = runs_of(store)
        assert sorted(int(r.data.tags["seed"]) for r in runs) == seeds
        folders = {r.data.tags["gaitbench.output_dir"] for r in runs}
        checkpoints = {r.data.tags["gaitbench.checkpoint"] for r in runs}
        assert len(folders) == 4 and len(checkpoints) == 4
        client = MlflowClient(store)
        for r in runs:
            assert r.info.status == "FINISHED"
            assert steps_of(store, r.info.run_id) == [1, 2]
            folder = Path(r.data.tags["gaitbench.output_dir"])
            assert (folder / "checkpoint.pkl").is_file()
            logged = client.download_artifacts(
                r.info.run_id, "config.yaml", str(tmp_path / r.info.run_id)
            )
            assert f"seed: {r.data.tags['seed']}" in Path(logged).read_text()
        later = start_cli([*quick, "seed=15"], tmp_path)
        _, stderr = later.communicate(timeout=300)
        assert later.returncode == 0, stderr[-3000:]
        assert len(runs_of(store)) == 5

    def test_two_multiruns_started_in_the_same_second(self, quick, tmp_path):
        """Two sweeps launched together get their own sweep folders and parent runs."""
        sweeps = [
            start_cli(["--multirun", f"seed={a},{b}", *quick], tmp_path)
            for a, b in ((0, 1), (2, 3))
        ]
        for process in sweeps:
            _, stderr = process.communicate(timeout=600)
            assert process.returncode == 0, stderr[-3000:]
        runs = runs_of(f"sqlite:///{tmp_path}/mlflow.db")
        parents = [r for r in runs if "gaitbench.sweep_dir" in r.data.tags]
        assert len(parents) == 2
        assert len({p.data.tags["gaitbench.sweep_dir"] for p in parents}) == 2
        for parent in parents:
            children = [
                r for r in runs if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id
            ]
            assert len(children) == 2 and parent.info.status == "FINISHED"
            seeds = {int(c.data.tags["seed"]) for c in children}
            assert seeds in ({0, 1}, {2, 3})
            for child in children:
                folder = Path(child.data.tags["gaitbench.output_dir"])
                assert folder.parent == Path(parent.data.tags["gaitbench.sweep_dir"])
        assert len({r.data.tags.get("gaitbench.output_dir") for r in runs} - {None}) == 4

    def test_run_logs_to_a_real_tracking_server(self, cli, quick, tmp_path):
        """Team use: a job logs over HTTP to `mlflow server` on localhost, and reads back whole."""
        with MlflowServer(tmp_path) as server:
            out = cli(
                [*quick, f"tracker.tracking_uri={server.uri}", f"output_dir={tmp_path}/out"],
                tmp_path,
            )
            assert out.returncode == 0, out.stderr[-3000:]
            runs, params, points = count_back(server.uri)
            assert runs == 1 and 20 <= params <= schema.MAX_PARAMS
            # 10 per generation, 2 anytime points, 9 summary metrics and the 6 of the true value
            assert points == 10 * 2 + 2 + 9 + 6
            (run,) = runs_of(server.uri)
            assert run.info.status == "FINISHED"
            artifacts = {a.path for a in MlflowClient(server.uri).list_artifacts(run.info.run_id)}
            assert "evaluations.csv" in artifacts


class MlflowServer:
    """A real ``mlflow server`` on 127.0.0.1 that can be stopped and started again on the
    same port and store, as a lab's server goes down and comes back."""

    def __init__(self, folder: Path) -> None:
        import socket

        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            self.port = probe.getsockname()[1]
        self.folder = folder
        self.uri = f"http://127.0.0.1:{self.port}"
        self.process: subprocess.Popen | None = None

    def start(self) -> None:
        import urllib.request

        self.process = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "mlflow",
                "server",
                "--host",
                "127.0.0.1",
                "--port",
                str(self.port),
                "--backend-store-uri",
                f"sqlite:///{self.folder}/server.db",
                "--default-artifact-root",
                str(self.folder / "server-artifacts"),
                "--workers",
                "1",
            ],
            cwd=self.folder,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # so stop() ends its worker processes too
        )

        def healthy() -> bool:
            try:
                urllib.request.urlopen(f"{self.uri}/health", timeout=2).close()
                return True
            except OSError:
                return False

        wait_for(healthy, timeout=120, what="mlflow server")

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGCONT)
            os.killpg(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:  # still draining the hung client's connections
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=30)
        self.process = None

    def freeze(self) -> None:
        """The server hangs: connections are accepted, nothing is answered."""
        os.killpg(self.process.pid, signal.SIGSTOP)

    def thaw(self) -> None:
        os.killpg(self.process.pid, signal.SIGCONT)

    def __enter__(self) -> "MlflowServer":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


@pytest.mark.slow
class TestServerLoss:
    @pytest.mark.parametrize("loss", ["stopped", "hung"])
    def test_lost_server_stops_the_run_in_bounded_time_and_resume_completes_it(
        self, cli, quick, tmp_path, store, loss
    ):
        """The server goes away mid-run: within the documented 30 s the run stops with one
        line saying how to resume, and once the server is back that command completes it,
        with the very result of a run never interrupted."""
        args = [*quick, "optimizer.generations=12", "sim.max_seconds=2.0", "seed=3"]
        with MlflowServer(tmp_path) as server:
            out_dir = tmp_path / "run"
            process = start_cli(
                [*args, f"output_dir={out_dir}", f"tracker.tracking_uri={server.uri}"], tmp_path
            )
            wait_for(lambda: (out_dir / "checkpoint.pkl").exists(), what="generation 1")
            server.stop() if loss == "stopped" else server.freeze()
            lost = time.monotonic()
            _, stderr = process.communicate(timeout=120)
            reaction = time.monotonic() - lost
            print(f"{loss} server: the run stopped {reaction:.1f} s after the loss")
            assert process.returncode == 1, stderr[-3000:]
            assert "Traceback" not in stderr
            (line,) = [text for text in stderr.splitlines() if "stopped answering" in text]
            assert reaction < 30 + 10, f"took {reaction:.0f} s"  # + one generation's episodes
            command = line.split("once the store is back: ")[1].split()
            assert command[:3] == ["python", "-m", "gaitbench"]

            server.start() if loss == "stopped" else server.thaw()
            resumed = cli(command[3:], tmp_path / "run")
            assert resumed.returncode == 0, resumed.stderr[-3000:]
            (run,) = runs_of(server.uri)
            assert run.info.status == "FINISHED"
            assert steps_of(server.uri, run.info.run_id) == list(range(1, 13))
            got = json.loads((out_dir / "best_chromosome.json").read_text())
        whole = cli(
            [*args, f"output_dir={tmp_path}/whole", f"tracker.tracking_uri={store}"], tmp_path
        )
        assert whole.returncode == 0, whole.stderr[-3000:]
        expected = json.loads((tmp_path / "whole" / "best_chromosome.json").read_text())
        assert got["genes"] == expected["genes"] and got["fitness"] == expected["fitness"]


class TestBadChromosomeFiles:
    @pytest.mark.parametrize("problem", ["short", "nan", "missing"])
    def test_bad_reference_file_is_named(self, cli_here, tmp_path, unopened_store, problem):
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
        out = cli_here(
            [f"gait.reference={path}", f"tracker.tracking_uri={unopened_store}"], tmp_path
        )
        assert out.returncode == 2, out.stderr[-2000:]
        assert str(path) in out.stderr or "reference" in out.stderr
        assert "Traceback" not in out.stderr
        assert not (tmp_path / "mlflow.db").exists()
