"""Shared helpers: run the real CLI in a subprocess, with a private MLflow store."""

import os

# One BLAS thread, as the CLI sets: two cores shared by threads made CMA-ES ~100x slower.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

#: Overrides that make a whole run take seconds: a tiny population, short episodes, one
#: process, a true value over 2 held-out worlds (8 by default).
QUICK = [
    "optimizer.pop_size=4",
    "optimizer.generations=2",
    "sim.max_seconds=1.0",
    "evaluator=serial",
    "final.worlds=2",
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


def forget_hydra() -> None:
    """Clear what a Hydra app leaves in its process (its global config search path and the
    job's ``HydraConfig``), so the next test's code runs as in a fresh process."""
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.hydra_config import HydraConfig

    GlobalHydra.instance().clear()
    HydraConfig.instance().cfg = None


@pytest.fixture
def cli_here(monkeypatch):
    """The CLI in this process, for tests of what a command says and its exit status that are
    not about processes: ``cli_here(args, cwd)`` returns a CompletedProcess as :func:`run_cli`
    does, an exception that escapes the CLI printed as Python would print it. It saves the
    interpreter's start and the imports (seconds) per call."""
    import contextlib
    import io
    import signal
    import traceback

    from gaitbench import cli as gaitbench_cli

    def run(args, cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
        with monkeypatch.context() as patch:
            patch.chdir(cwd)
            patch.setattr(sys, "argv", ["gaitbench", *args])
            for key in ("MLFLOW_TRACKING_URI", "MLFLOW_RUN_ID", gaitbench_cli.LAUNCH_ID_ENV):
                patch.delenv(key, raising=False)
            for key, value in (env or {}).items():
                patch.setenv(key, value)
            handler = signal.getsignal(signal.SIGTERM)
            out, err = io.StringIO(), io.StringIO()
            status = 0
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    gaitbench_cli.main()
                except SystemExit as stop:
                    code = stop.code
                    status = code if isinstance(code, int) else (0 if code is None else 1)
                    if isinstance(code, str):
                        print(code, file=sys.stderr)
                except BaseException:  # noqa: BLE001 -- as the interpreter reports it
                    traceback.print_exc()
                    status = 1
                finally:
                    signal.signal(signal.SIGTERM, handler)
                    forget_hydra()
        return subprocess.CompletedProcess(args, status, out.getvalue(), err.getvalue())

    return run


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


@pytest.fixture(scope="session")
def migrated_store(tmp_path_factory) -> Path:
    """An empty sqlite MLflow store, created once per test session: MLflow's schema migrations
    take seconds for every new store, a copy takes a millisecond."""
    from mlflow.tracking import MlflowClient

    path = tmp_path_factory.mktemp("migrated-store") / "mlflow.db"
    MlflowClient(tracking_uri=f"sqlite:///{path}").search_experiments()
    return path


def copy_store(template: Path, folder: Path) -> str:
    """A new empty store in ``folder``, copied from ``template``, with its Default experiment's
    artifacts in ``folder`` as a store created there would have them; returns its URI."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "mlflow.db"
    shutil.copyfile(template, path)
    with sqlite3.connect(path) as db:
        db.execute(
            "UPDATE experiments SET artifact_location = ? WHERE experiment_id = 0",
            (str(folder / "mlruns" / "0"),),
        )
    return f"sqlite:///{path}"


@pytest.fixture
def store(tmp_path, migrated_store) -> str:
    """An empty, ready sqlite MLflow store in this test's directory; its tracking URI."""
    return copy_store(migrated_store, tmp_path)


@pytest.fixture
def unopened_store(tmp_path) -> str:
    """A tracking URI whose sqlite file does not exist yet: for runs that must be refused
    before they create a store."""
    return f"sqlite:///{tmp_path}/mlflow.db"


@pytest.fixture
def new_store(migrated_store):
    """:func:`copy_store` from this session's migrated store: ``new_store(folder)`` -> URI."""
    return lambda folder: copy_store(migrated_store, Path(folder))


def log_tracked_run(
    uri: str,
    experiment: str,
    folder: Path,
    *,
    optimizer: str,
    problem: str,
    targets: list[float],
    seed: int,
    fitness: list[float],
    pop: int,
    chromosome: list[float],
    gait: str = "stub",
    faithful: float | None = None,
    metrics: dict[str, float] | None = None,
) -> str:
    """One finished run written through the real MLflow tracker's lifecycle hooks, beside the
    run's own files (``RunFiles``), dispatched by a plugin manager as in the run loop, with
    ``fitness`` as its evaluations in order (``pop`` per generation) and a config with the
    ``problem`` and ``budget`` sections; returns the run id. ``gait``: the gait model's plugin
    name; ``faithful``: the best gait's fitness in a final re-evaluation at 2 ms, logged as
    the ``final/*`` metrics of a run made before the true value; ``metrics``: more final
    metrics (e.g. ``true/*``), logged to the run once it ended."""
    import numpy as np
    from gaitbench_plugins.mlflow.tracker import MlflowTracker
    from omegaconf import OmegaConf

    from gaitbench.genome import GeneLayout
    from gaitbench.plugins import make_plugin_manager
    from gaitbench.records import Evaluation, GenerationSummary, RunInfo, RunResult
    from gaitbench.results.artifacts import RunFiles

    tracker_cfg = {"plugin": "mlflow", "tracking_uri": uri, "experiment": experiment}
    tracker_cfg |= {"run_name": None}
    cfg = OmegaConf.create(
        {
            "seed": seed,
            "sim": {"plugin": "stub", "max_seconds": 1.0},
            "gait": {"plugin": gait},
            "fitness": {"plugin": "salehi2018_forward"},
            "optimizer": {
                "plugin": "genetic",
                "name": optimizer,
                "pop_size": pop,
                "generations": len(fitness) // pop,
            },
            "problem": {"name": problem, "targets": list(targets)},
            "budget": {"evaluations": len(fitness), "target": None},
            "tracker": tracker_cfg,
        }
    )
    n = len(chromosome)
    layout = GeneLayout(
        names=tuple(f"g{i}" for i in range(n)),
        planes=("sagittal",) * n,
        kinds=("poly",) * n,
        lower=np.zeros(n),
        upper=np.ones(n),
    )
    out = folder / f"{optimizer}-{problem}-{seed}"
    out.mkdir(parents=True)
    info = RunInfo(cfg, layout, seed, out, gait=object())
    tracker = MlflowTracker(cfg.tracker)
    hooks = make_plugin_manager(load_entry_points=False)
    hooks.register(RunFiles())
    hooks.register(tracker)
    hooks.hook.gaitbench_run_start(run=info)
    best_x = np.array(chromosome, dtype=float)
    evaluations, generations = [], []
    for generation, start in enumerate(range(0, len(fitness), pop), start=1):
        batch = [
            Evaluation(
                fitness=float(value),
                termination="timeout",
                distance=float(value),
                lateral_drift=0.0,
                sim_seconds=1.0,
                wall_seconds=0.01,
                generation=generation,
                chromosome_id=start + offset,
            )
            for offset, value in enumerate(fitness[start : start + pop])
        ]
        for evaluation in batch:
            hooks.hook.gaitbench_evaluation_end(run=info, evaluation=evaluation)
        evaluations += batch
        best = max(evaluations, key=lambda e: e.fitness)
        summary = GenerationSummary(
            generation=generation,
            fitness=np.array([e.fitness for e in batch]),
            best_fitness=best.fitness,
            best_chromosome=best_x,
            best_evaluation=best,
            evaluations_requested=len(evaluations),
            episodes_simulated=len(evaluations),
            wall_seconds=0.1 * generation,
            episode_wall_seconds=0.01 * len(evaluations),
            distinct_share=1.0,
            failures=0,
        )
        hooks.hook.gaitbench_generation_end(run=info, generation=summary)
        generations.append(summary)
    result = RunResult(
        best_fitness=best.fitness,
        best_chromosome=best_x,
        best_evaluation=best,
        generations=generations,
        evaluations=evaluations,
        evaluations_requested=len(evaluations),
        episodes_simulated=len(evaluations),
        wall_seconds=0.1 * len(generations),
        episode_wall_seconds=0.01 * len(evaluations),
        output_dir=out,
    )
    hooks.hook.gaitbench_run_end(run=info, status="FINISHED", result=result)
    if faithful is not None:  # as a run logged before the true value has it
        from gaitbench.results import schema

        metrics = {
            schema.FINAL_TIME_STEP: 0.002,
            schema.FINAL_EPISODES: 1.0,
            schema.FINAL_WALL_SECONDS: 0.1,
            schema.FAITHFUL_BEST_FITNESS: float(faithful),
            schema.FAITHFUL_BEST_DISTANCE: best.distance,
            schema.FAITHFUL_TOP_FITNESS: float(faithful),
            schema.FAITHFUL_GAP: float(faithful) - best.fitness,
            **(metrics or {}),
        }
    if metrics:
        from mlflow.tracking import MlflowClient

        for key, value in metrics.items():
            MlflowClient(tracking_uri=uri).log_metric(tracker.run_id, key, value, step=0)
    return tracker.run_id


@pytest.fixture(scope="session")
def tracked_run():
    """:func:`log_tracked_run`, as a fixture (test modules are not importable from each other)."""
    return log_tracked_run
