"""A real two-node Ray cluster on loopback: a head and a second node started with Ray's own CLI
(two raylets, one CPU each), sweeps of real MuJoCo episodes whose actors run on both nodes
(read back from Ray's state API), every run FINISHED and bit-identical to the same sweep with
``evaluator=process``; two jobs at once (joblib launcher) each take their share of the cluster.

The nodes are stopped by the ids of the processes they started (every Ray process carries this
test's marker in its environment), not by ``ray stop``, which would end any other Ray on the
machine too.
"""

import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

import pytest

from gaitbench.testing import processes_with

#: One Ray at a time: pytest-xdist runs every Ray test in one worker.
pytestmark = pytest.mark.xdist_group("ray")

#: Seconds one `ray start` may take, and one sweep.
START_TIMEOUT = 120
SWEEP_TIMEOUT = 300

#: Two jobs of real MuJoCo episodes: population 4, 8 evaluations, 2-s episodes.
JOB = [
    "sim=mujoco",
    "optimizer.pop_size=4",
    "budget.evaluations=8",
    "sim.max_seconds=2.0",
    "finish.replay=false",
    "seed=0,1",
]


def free_ports(n: int) -> list[int]:
    sockets = [socket.socket() for _ in range(n)]
    for s in sockets:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return ports


def stop_nodes(marker: str) -> list[int]:
    """SIGTERM every process of this cluster, SIGKILL what is left after 15 s; the survivors."""
    for sig, wait in ((signal.SIGTERM, 15.0), (signal.SIGKILL, 5.0)):
        for pid in processes_with(marker):
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        while processes_with(marker) and time.monotonic() < deadline:
            time.sleep(0.2)
    return processes_with(marker)


class Cluster:
    """A Ray head and one more node on 127.0.0.1, one CPU each, each with its own ports."""

    def __init__(self) -> None:
        self.ray = str(Path(sys.executable).with_name("ray"))
        key, value = "GAITBENCH_RAY_TEST", str(uuid.uuid4())
        self.marker = f"{key}={value}"
        # A short folder: Ray's socket paths under it must stay below the 107-byte limit.
        self.folder = tempfile.mkdtemp(prefix="gbray-", dir="/tmp")
        self.env = {**os.environ, key: value, "RAY_USAGE_STATS_ENABLED": "0"}
        self.env.pop("RAY_ADDRESS", None)
        gcs, dashboard, self.client_port = free_ports(3)
        self.address = f"127.0.0.1:{gcs}"
        self.dashboard = f"http://127.0.0.1:{dashboard}"

    def start_nodes(self) -> None:
        gcs, dashboard = self.address.split(":")[1], self.dashboard.rsplit(":", 1)[1]
        self.start(
            "--head",
            f"--port={gcs}",
            "--include-dashboard=true",
            "--dashboard-host=127.0.0.1",
            f"--dashboard-port={dashboard}",
            f"--ray-client-server-port={self.client_port}",
            f"--temp-dir={self.folder}",
        )
        self.start(f"--address={self.address}")

    def start(self, *args: str) -> None:
        node, objects, metrics, agent_http, agent_grpc, runtime_env = free_ports(6)
        low = free_ports(1)[0]
        command = [
            self.ray,
            "start",
            *args,
            "--node-ip-address=127.0.0.1",
            "--num-cpus=1",
            "--num-gpus=0",
            "--disable-usage-stats",
            f"--node-manager-port={node}",
            f"--object-manager-port={objects}",
            f"--metrics-export-port={metrics}",
            f"--dashboard-agent-listen-port={agent_http}",
            f"--dashboard-agent-grpc-port={agent_grpc}",
            f"--runtime-env-agent-port={runtime_env}",
            f"--min-worker-port={low}",
            f"--max-worker-port={low + 50}",
        ]
        done = subprocess.run(
            command, env=self.env, capture_output=True, text=True, timeout=START_TIMEOUT
        )
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]

    def stop(self) -> list[int]:
        survivors = stop_nodes(self.marker)
        shutil.rmtree(self.folder, ignore_errors=True)
        return survivors


@pytest.fixture(scope="module")
def cluster():
    nodes = Cluster()
    try:
        nodes.start_nodes()
        yield nodes
    finally:
        assert nodes.stop() == [], "a Ray process outlived the test"


def sweep(cli, folder: Path, *overrides: str) -> str:
    """Run a multirun of :data:`JOB` into its own store; return the store's URI."""
    folder.mkdir()
    store = f"sqlite:///{folder}/mlflow.db"
    done = cli(
        [
            "--multirun",
            *JOB,
            *overrides,
            f"tracker.tracking_uri={store}",
            f"hydra.sweep.dir={folder}/sweep",
        ],
        folder,
        timeout=SWEEP_TIMEOUT,
        env={"RAY_USAGE_STATS_ENABLED": "0"},
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return store


def results(store: str) -> dict:
    """The sweep as {seed: (evaluations without their wall times, the best chromosome)}, after
    checking its MLflow structure: one parent FINISHED, every job FINISHED and nested under it."""
    from mlflow.tracking import MlflowClient

    client = MlflowClient(store)
    runs = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    parents = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
    children = [r for r in runs if "mlflow.parentRunId" in r.data.tags]
    assert len(parents) == 1 and parents[0].info.status == "FINISHED"
    assert {r.data.tags["mlflow.parentRunId"] for r in children} == {parents[0].info.run_id}
    assert all(r.info.status == "FINISHED" for r in children)
    found = {}
    for run in children:
        folder = Path(run.data.tags["gaitbench.output_dir"])
        with (folder / "evaluations.csv").open() as rows:
            evaluations = list(csv.DictReader(rows))
        for row in evaluations:
            row.pop("wall_seconds")
        best = json.loads((folder / "best_chromosome.json").read_text())
        best["evaluation"].pop("wall_seconds")
        found[run.data.tags["seed"]] = (evaluations, best)
    assert sorted(found) == ["0", "1"]
    return found


def job_intervals(store: str) -> list[tuple[int, int]]:
    from mlflow.tracking import MlflowClient

    client = MlflowClient(store)
    runs = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    return [
        (r.info.start_time, r.info.end_time) for r in runs if "mlflow.parentRunId" in r.data.tags
    ]


def our_actors(cluster: Cluster, seen: set[str]) -> list:
    """The evaluator's actors Ray's state API knows, other than ``seen``: alive or dead."""
    from ray.util.state import list_actors

    actors = list_actors(
        address=cluster.dashboard,
        filters=[("class_name", "=", "_PipelineActor")],
        limit=1000,
        raise_on_missing_output=False,
    )
    return [a for a in actors if a.actor_id not in seen]


def nodes_of_episodes(cluster: Cluster, actors: list) -> set[str]:
    """The nodes on which these actors ran episodes (``evaluate`` calls), by the state API."""
    from ray.util.state import list_tasks

    ids = {a.actor_id for a in actors}
    tasks = list_tasks(
        address=cluster.dashboard,
        filters=[("func_or_class_name", "=", "_PipelineActor.evaluate")],
        limit=10000,
        raise_on_missing_output=False,
    )
    return {t.node_id for t in tasks if t.actor_id in ids and t.state == "FINISHED"}


def test_example_cluster_yaml_passes_rays_schema():
    """docs/ray-cluster.yaml, shown in docs/ray.md, is a config `ray up` accepts."""
    import yaml
    from ray.autoscaler._private.util import prepare_config, validate_config

    path = Path(__file__).parents[1] / "docs" / "ray-cluster.yaml"
    config = yaml.safe_load(path.read_text())
    validate_config(prepare_config(config))
    assert config["provider"]["type"] == "local"
    assert any("pip install" in command for command in config["setup_commands"])


@pytest.mark.slow
def test_sweeps_on_a_two_node_cluster_equal_the_process_evaluator(cli, tmp_path, cluster):
    from ray.util.state import list_nodes

    nodes = {n.node_id for n in list_nodes(address=cluster.dashboard) if n.state == "ALIVE"}
    assert len(nodes) == 2

    expected = results(sweep(cli, tmp_path / "process", "evaluator=process"))

    # One job after another, each with one actor per cluster CPU: both nodes run episodes.
    on_ray = sweep(cli, tmp_path / "ray", "evaluator=ray", f"evaluator.address={cluster.address}")
    assert results(on_ray) == expected
    actors = our_actors(cluster, set())
    assert len(actors) == 2 and {a.node_id for a in actors} == nodes
    assert nodes_of_episodes(cluster, actors) == nodes

    # Two jobs at once: each takes half the cluster, one actor, so both still get CPUs.
    together = sweep(
        cli,
        tmp_path / "joblib",
        "evaluator=ray",
        f"evaluator.address={cluster.address}",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
    )
    assert results(together) == expected
    (a_start, a_end), (b_start, b_end) = job_intervals(together)
    assert a_start < b_end and b_start < a_end, "the two jobs did not run at the same time"
    second = our_actors(cluster, {a.actor_id for a in actors})
    assert len(second) == 2 and {a.node_id for a in second} == nodes
    assert nodes_of_episodes(cluster, second) == nodes
