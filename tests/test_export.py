"""``python -m gaitbench export``: IOHprofiler data that ioh's own logger would have written and
that iohinspector reads back with the runs' best-so-far traces."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from gaitbench.analysis import ioh_export
from gaitbench.commands import export

TARGETS = [0.2, 0.4, 0.6]
#: (optimizer, problem, seed) -> fitness per evaluation (2 per generation); a cached duplicate
#: (the same value again) and a last evaluation worse than the best are in there.
FITNESS = {
    ("ga4", "paper", 0): [0.1, 0.05, 0.3, 0.3, 0.7, 0.2],
    ("ga4", "paper", 1): [0.2, 0.6, 0.1, 0.61, 0.61, 0.65],
    ("cmaes", "paper", 0): [0.0, 0.0, 0.4, 0.1, 0.1, 0.1],
    ("cmaes", "paper", 1): [0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
    ("ga4", "speed", 0): [0.01, 0.03, 0.02, 0.05, 0.04, 0.08],
}
CHROMOSOME = [0.5, 0.25, -0.75]


@pytest.fixture(scope="module")
def store(tmp_path_factory, tracked_run):
    folder = tmp_path_factory.mktemp("export")
    uri = f"sqlite:///{folder / 'mlflow.db'}"
    for (optimizer, problem, seed), fitness in FITNESS.items():
        tracked_run(
            uri,
            "sweep",
            folder / "runs",
            optimizer=optimizer,
            problem=problem,
            targets=TARGETS,
            seed=seed,
            fitness=fitness,
            pop=2,
            chromosome=CHROMOSOME,
        )
    return folder, uri


@pytest.fixture(scope="module")
def exported(store, tmp_path_factory):
    _, uri = store
    out = tmp_path_factory.mktemp("ioh")
    export.main(["sweep", "--tracking-uri", uri, "--out", str(out)])
    return out


def test_layout_one_folder_per_optimiser(exported):
    assert sorted(p.name for p in exported.iterdir()) == ["cmaes", "ga4"]
    assert (exported / "ga4" / "IOHprofiler_f1_paper.json").is_file()
    assert (exported / "ga4" / "IOHprofiler_f4_speed.json").is_file()
    assert (exported / "ga4" / "data_f1_paper" / "IOHprofiler_f1_DIM3.dat").is_file()
    meta = json.loads((exported / "ga4" / "IOHprofiler_f1_paper.json").read_text())
    assert meta["maximization"] is True and meta["algorithm"]["name"] == "ga4"
    runs = meta["scenarios"][0]["runs"]
    assert [r["instance"] for r in runs] == [0, 1]
    assert runs[0]["best"] == {"evals": 5, "y": 0.7, "x": CHROMOSOME}


def test_iohinspector_reads_the_best_so_far_traces(exported):
    """iohinspector's DataManager (the Python side of IOHanalyzer) loads every run; its rows
    give each run's best so far at every evaluation, as the tracker logged them."""
    from iohinspector import DataManager

    manager = DataManager()
    for folder in sorted(exported.iterdir()):
        manager.add_folder(str(folder))
    frame = manager.load(monotonic=False, include_meta_data=True)
    assert frame["dimension"].unique().to_list() == [3]
    found = set()
    for (algorithm, problem, instance), rows in frame.group_by(
        ["algorithm_name", "function_name", "instance"]
    ):
        fitness = FITNESS[(algorithm, problem, instance)]
        found.add((algorithm, problem, instance))
        evaluations = rows["evaluations"].to_numpy()
        best = np.maximum.accumulate(rows["raw_y"].to_numpy())
        expected = np.maximum.accumulate(fitness)[evaluations - 1]
        np.testing.assert_allclose(best, expected)
        assert evaluations[-1] == len(fitness)  # the last evaluation is always logged
        # every improvement of the best so far is a row
        improved = {i + 1 for i in range(len(fitness)) if fitness[i] > max(fitness[:i], default=-1)}
        assert improved <= set(evaluations.tolist())
    assert found == set(FITNESS)


def test_same_files_as_ioh_analyzer(tmp_path):
    """The same runs logged by ioh's own Analyzer (a wrapped problem replaying the fitness)
    give the same .dat text and the same meta data, but for ids, version and suite."""
    import ioh

    from gaitbench.analysis.runs import ProblemRun

    runs = [
        ProblemRun(f"r{seed}", "ga4", "paper", str(seed), tuple(TARGETS), 6, np.array(f), 6, max(f))
        for (optimizer, problem, seed), f in FITNESS.items()
        if (optimizer, problem) == ("ga4", "paper")
    ]
    ioh_export.write(runs, tmp_path / "ours", {r.run_id: CHROMOSOME for r in runs})

    replay = iter(())
    ioh.wrap_problem(
        lambda x: next(replay), name="paper", optimization_type=ioh.OptimizationType.MAX
    )
    logger = ioh.logger.Analyzer(
        root=str(tmp_path), folder_name="theirs", algorithm_name="ga4", algorithm_info="gaitbench"
    )
    for run in runs:
        problem = ioh.get_problem("paper", instance=int(run.seed), dimension=len(CHROMOSOME))
        problem.attach_logger(logger)
        replay = iter(run.fitness.tolist())
        for _ in run.fitness:
            problem(np.array(CHROMOSOME))
        problem.reset()
    logger.close()

    theirs = json.loads(next((tmp_path / "theirs").glob("*.json")).read_text())
    ours = json.loads((tmp_path / "ours" / "ga4" / "IOHprofiler_f1_paper.json").read_text())
    fid = theirs["function_id"]
    their_dat = (tmp_path / "theirs" / theirs["scenarios"][0]["path"]).read_text()
    our_dat = (tmp_path / "ours" / "ga4" / ours["scenarios"][0]["path"]).read_text()
    assert our_dat == their_dat
    for meta in (ours, theirs):
        del meta["version"], meta["suite"], meta["function_id"], meta["scenarios"][0]["path"]
    assert ours == theirs, f"function id {fid}"


def _cli(args: list[str], cwd) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    return subprocess.run(
        [sys.executable, "-m", "gaitbench", "export", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_cli_unknown_run_is_one_line_and_exit_2(store):
    folder, _ = store
    result = _cli(["nosuchid"], folder)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert [line for line in result.stderr.splitlines() if "error" in line.lower()] == [
        "gaitbench export: error: 'nosuchid' is neither a run id nor an experiment name "
        "in this store"
    ]


def test_cli_missing_store_exit_2(tmp_path):
    result = _cli(["sweep"], tmp_path)
    assert result.returncode == 2 and "no MLflow store at" in result.stderr
    assert not (tmp_path / "mlflow.db").exists()
