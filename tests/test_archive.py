"""Archives: written from a real MLflow store, read back without it (``report DIR``), compared
against (``report --against``), checked by sha256, re-run (``verify``) and used to resume a
sweep (``hydra.sweeper.skip_finished``)."""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from gaitbench import archive
from gaitbench.commands import archive as archive_command
from gaitbench.commands import report

TARGETS = [0.3, 0.6, 0.9]
#: Each run's fitness per evaluation (pop 4, 2 generations), by optimiser; seed s adds s/100.
FITNESS = {
    "ga1": [0.1, 0.2, 0.3, 0.2, 0.3, 0.4, 0.2, 0.1],
    "ga2": [0.2, 0.1, 0.4, 0.3, 0.5, 0.7, 0.6, 0.2],
    "ga4": [0.3, 0.2, 0.1, 0.5, 0.6, 0.9, 0.95, 0.4],
}


def log_sweep(tracked_run, uri, folder, experiment, optimizers, seeds=(0, 1, 2), budget=8):
    """Finished runs of ``optimizers`` x ``seeds`` on problem ``paper`` in ``experiment``."""
    for name in optimizers:
        for seed in seeds:
            fitness = [f + seed / 100 for f in FITNESS[name]][:budget]
            fitness += [0.0] * (budget - len(fitness))
            tracked_run(
                uri,
                experiment,
                folder / experiment,
                optimizer=name,
                problem="paper",
                targets=TARGETS,
                seed=seed,
                fitness=fitness,
                pop=4,
                chromosome=[0.1 * seed, 0.5, 0.9],
            )


def resign(folder: Path) -> None:
    """Rewrite the manifest's checksums, as someone who altered a record on purpose would."""
    manifest = json.loads((folder / archive.MANIFEST).read_text())
    for name, entry in manifest["files"].items():
        entry["sha256"] = archive.sha256(folder / name)
        entry["bytes"] = (folder / name).stat().st_size
    (folder / archive.MANIFEST).write_text(json.dumps(manifest))


def set_column(folder: Path, name: str, column: str, values: list) -> None:
    """Replace (or add) a column of one of the archive's tables."""
    table = pq.read_table(folder / name)
    array = pa.array(values)
    if column in table.column_names:
        table = table.set_column(table.column_names.index(column), column, array)
    else:
        table = table.append_column(column, array)
    pq.write_table(table, folder / name)


@pytest.fixture
def archived(tracked_run, store, tmp_path):
    """An archive of ga1 and ga2 x seeds 0-2 (experiment ``base``), and its store."""
    log_sweep(tracked_run, store, tmp_path, "base", ["ga1", "ga2"])
    out = tmp_path / "archive"
    archive_command.main(["base", "--out", str(out), "--tracking-uri", store])
    return out, store


class TestArchive:
    def test_one_row_per_run_with_its_protocol_metrics_and_versions(self, archived):
        """Each run is one row: protocol columns, optimiser hash, seed, every final metric,
        evaluations to each target."""
        out, _ = archived
        runs = pq.read_table(out / archive.RUNS).to_pylist()
        assert sorted((r["optimizer"], r["seed"]) for r in runs) == [
            (o, str(s)) for o in ("ga1", "ga2") for s in range(3)
        ]
        row = next(r for r in runs if r["optimizer"] == "ga2" and r["seed"] == "0")
        assert (row["problem"], row["budget"], row["sim"]) == ("paper", "8", "stub")
        assert len({r["protocol"] for r in runs}) == 1
        assert len({r["optimizer_hash"] for r in runs}) == 2
        assert row["metrics.fitness/final_best"] == 0.7
        assert row["targets"] == TARGETS
        assert row["evaluations_to_targets"] == [3.0, 6.0, float("inf")]

    def test_evaluations_curves_and_best_genes_by_name(self, archived):
        """The evaluations in order, the anytime curve, and the best chromosome's genes."""
        out, _ = archived
        evaluations = pq.read_table(out / archive.EVALUATIONS)
        assert evaluations.num_rows == 6 * 8
        curves = pq.read_table(out / archive.CURVES).to_pylist()
        assert "fitness/best_by_evaluations" in {c["metric"] for c in curves}
        genes = pq.read_table(out / archive.CHROMOSOMES).to_pylist()
        assert {g["gene"] for g in genes} == {"g0", "g1", "g2"}

    def test_manifest_lists_each_file_with_its_sha256_and_size(self, archived):
        out, _ = archived
        manifest = json.loads((out / archive.MANIFEST).read_text())
        assert set(manifest["files"]) == set(archive.TABLES)
        for name, entry in manifest["files"].items():
            assert entry["sha256"] == hashlib.sha256((out / name).read_bytes()).hexdigest()
            assert entry["bytes"] == (out / name).stat().st_size
        assert manifest["command"].startswith("python -m gaitbench archive base --out")
        assert manifest["sweeps"][0]["runs"] == 6

    def test_a_folder_that_holds_files_is_refused(self, archived, capsys):
        out, store = archived
        with pytest.raises(SystemExit) as exit:
            archive_command.main(["base", "--out", str(out), "--tracking-uri", store])
        assert exit.value.code == 2
        assert "--out" in capsys.readouterr().err


def test_the_docs_name_every_table_and_protocol_column():
    """docs/archive.md describes the archive this code writes."""
    text = (Path(__file__).parents[1] / "docs" / "archive.md").read_text()
    for name in (*archive.TABLES, archive.MANIFEST, *archive.PROTOCOL, *archive.PROTOCOL_COLUMNS):
        assert f"`{name}`" in text, name
    for name in archive.EVALUATION_COLUMNS:
        assert f"`{name}`" in text, name


class TestReadBack:
    def test_report_from_the_archive_needs_no_mlflow(self, archived, tmp_path):
        """``report DIR`` runs with MLflow unimportable, and writes the store's report (but
        for the line that says where the runs were read from)."""
        out, store = archived
        code = (
            "import sys; sys.modules['mlflow'] = None\n"
            "from gaitbench.commands import report\n"
            f"report.main([{str(out)!r}, '--out', {str(tmp_path / 'from_archive')!r}])\n"
        )
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        report.main(["base", "--out", str(tmp_path / "from_store"), "--tracking-uri", store])

        def body(name: str) -> list[str]:
            text = (tmp_path / name / "report.md").read_text().splitlines()
            return [line for line in text if not line.startswith("Sweep `")]

        assert body("from_archive") == body("from_store")

    def test_an_altered_file_is_one_line_and_exit_2(self, archived, cli, tmp_path):
        out, _ = archived
        path = out / archive.EVALUATIONS
        data = bytearray(path.read_bytes())
        data[len(data) // 2] ^= 1
        path.write_bytes(bytes(data))
        done = cli(["report", str(out)], cwd=tmp_path)
        assert done.returncode == 2
        assert done.stderr.count("\n") == 1
        assert "evaluations.parquet: sha256" in done.stderr
        assert "Traceback" not in done.stderr


class TestAgainst:
    def test_pairs_new_runs_with_the_archived_by_seed(
        self, archived, tracked_run, tmp_path, capsys
    ):
        """A new optimiser's runs join the archived baselines in one report."""
        out, store = archived
        log_sweep(tracked_run, store, tmp_path, "new", ["ga4"])
        target = tmp_path / "report"
        report.main(["new", "--against", str(out), "--out", str(target), "--tracking-uri", store])
        assert "seeds in both: 0, 1, 2" in capsys.readouterr().out
        text = (target / "report.md").read_text()
        for name in ("ga1", "ga2", "ga4"):
            assert f"| {name} |" in text

    def test_the_same_optimiser_in_both_is_refused(self, archived, tracked_run, tmp_path, capsys):
        out, store = archived
        log_sweep(tracked_run, store, tmp_path, "again", ["ga1"], seeds=(0,))
        with pytest.raises(SystemExit) as exit:
            report.main(["again", "--against", str(out), "--tracking-uri", store])
        assert exit.value.code == 2
        assert "both ga1 seed 0 on paper" in capsys.readouterr().err

    def test_a_protocol_difference_names_the_keys(self, archived, tracked_run, tmp_path, capsys):
        out, store = archived
        log_sweep(tracked_run, store, tmp_path, "longer", ["ga4"], seeds=(0,), budget=12)
        with pytest.raises(SystemExit) as exit:
            report.main(["longer", "--against", str(out), "--tracking-uri", store])
        assert exit.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1
        assert "budget.evaluations 12 here, 8 archived" in err

    def test_a_version_difference_is_named(self, archived, tracked_run, tmp_path, capsys):
        out, store = archived
        set_column(out, archive.RUNS, "tags.versions.numpy", ["1.0.0"] * 6)
        resign(out)
        log_sweep(tracked_run, store, tmp_path, "new", ["ga4"], seeds=(0,))
        report.main(
            ["new", "--against", str(out), "--out", str(tmp_path / "r"), "--tracking-uri", store]
        )
        err = capsys.readouterr().err
        assert re.search(r"numpy \S+ here, 1\.0\.0 archived", err), err

    def test_not_an_archive_is_one_line(self, archived, tmp_path, capsys):
        _, store = archived
        with pytest.raises(SystemExit) as exit:
            report.main(["base", "--against", str(tmp_path), "--tracking-uri", store])
        assert exit.value.code == 2
        assert "not an archive" in capsys.readouterr().err


def test_runs_that_differ_only_in_how_they_are_scored_pair():
    """The true value's step and the terminal's verbosity are no part of the protocol: a run
    made before the true value pairs with one scored by it; another optimisation step does not."""
    from gaitbench.config import compose

    base = compose(["problem=paper"])
    scored = compose(["problem=paper", "sim.final_time_step=0.002", "sim.verbose=true"])
    other_step = compose(["problem=paper", "sim.time_step=0.004"])
    assert archive.protocol_of(base) == archive.protocol_of(scored)
    assert archive.job_of(base) == archive.job_of(scored)
    assert archive.protocol_of(base) != archive.protocol_of(other_step)
    assert "sim.final_time_step" not in archive.protocol_of(base)


def test_verify_draws_the_same_runs_for_the_same_seed():
    """The runs ``verify`` re-runs depend on ``--seed`` alone, never more than there are."""
    from gaitbench.commands.verify import drawn

    ids = [f"run{i}" for i in range(20)]
    assert drawn(ids, 5, 0) == drawn(list(reversed(ids)), 5, 0)
    assert drawn(ids, 5, 0) != drawn(ids, 5, 1)
    assert drawn(ids, 50, 0) == sorted(ids)


def test_verify_refuses_a_folder_that_is_no_archive(cli_here, tmp_path):
    done = cli_here(["verify", str(tmp_path), "--runs", "2"], cwd=tmp_path)
    assert done.returncode == 2
    assert (
        done.stderr.strip()
        == f"gaitbench verify: error: {tmp_path} is not an archive: it has no manifest.json"
    )


# --- real runs: verify and resumed sweeps ------------------------------------------------------

QUICK_PAPER = [
    "problem=paper",
    "optimizer.pop_size=4",
    "optimizer.generations=2",
    "sim.max_seconds=1.0",
    "evaluator=serial",
    "finish.replay=false",
    "final.worlds=2",
]


def parent_of(output: str) -> str:
    return re.search(r"MLflow parent run (\w+)", output).group(1)


def multirun(cli, cwd: Path, store: str, *overrides: str) -> str:
    """A real multirun; returns its output."""
    args = ["--multirun", *QUICK_PAPER, f"tracker.tracking_uri={store}", *overrides]
    done = cli(args, cwd=cwd, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout + done.stderr


@pytest.mark.slow
def test_verify_passes_then_names_what_an_altered_record_changed(cli, store, tmp_path):
    """A re-run is bit-identical to its record; with the record altered (and re-signed),
    verify names each altered field, by how much, and the versions side by side."""
    parent = parent_of(multirun(cli, tmp_path, store, "optimizer=ga4", "seed=0"))
    out = tmp_path / "archive"
    assert (
        cli(["archive", parent, "--out", str(out), "--tracking-uri", store], tmp_path).returncode
        == 0
    )
    done = cli(["verify", str(out), "--runs", "1"], tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "bit-identical" in done.stdout

    runs = pq.read_table(out / archive.RUNS)
    best = runs["metrics.fitness/final_best"][0].as_py()
    set_column(out, archive.RUNS, "metrics.fitness/final_best", [best + 0.001])
    set_column(out, archive.RUNS, "tags.versions.numpy", ["1.0.0"])
    evaluations = pq.read_table(out / archive.EVALUATIONS)
    fitness = evaluations["fitness"].to_pylist()
    fitness[3] += 0.5
    set_column(out, archive.EVALUATIONS, "fitness", fitness)
    resign(out)
    done = cli(["verify", str(out), "--runs", "1"], tmp_path)
    assert done.returncode == 1
    assert re.search(
        r"fitness/final_best: \S+ recorded, \S+ here \(difference -0\.001\)", done.stdout
    )
    assert "evaluations: 1 of 8 fitness values differ, the first at chromosome_id 3" in done.stdout
    assert re.search(r"numpy\s+1\.0\.0 \| \S+\s+<- differs", done.stdout)


def comparable(folder: Path) -> dict[str, list[dict]]:
    """An archive's tables without what differs between two launches of the same jobs (run
    ids, sweeps, clocks, the store's experiment), runs keyed by (optimiser, seed)."""
    runs = pq.read_table(folder / archive.RUNS).to_pylist()
    key = {r["run_id"]: (r["optimizer"], r["seed"]) for r in runs}
    volatile = re.compile(
        r"^(run_id|sweep|parent_id|start_ms|end_ms|metrics\.time/.*|.*wall_seconds)$"
    )
    out: dict[str, list[dict]] = {}
    for row in runs:
        row["config"] = {k: v for k, v in json.loads(row["config"]).items() if k != "output_dir"}
    out[archive.RUNS] = sorted(
        ({k: v for k, v in r.items() if not volatile.match(k)} for r in runs),
        key=lambda r: (r["optimizer"], r["seed"]),
    )
    for name in (archive.EVALUATIONS, archive.CURVES, archive.CHROMOSOMES):
        rows = pq.read_table(folder / name).to_pylist()
        for row in rows:
            row["run_id"] = key[row["run_id"]]
        out[name] = sorted(rows, key=lambda r: json.dumps(r, sort_keys=True))
    return out


def interrupted(cwd: Path, store: str, args: list[str], after: int) -> str:
    """A real multirun stopped by SIGINT (Ctrl-C) once ``after`` of its jobs have ended;
    returns its output."""
    import os
    import signal

    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("MLFLOW_TRACKING_URI", None)
    command = [sys.executable, "-m", "gaitbench", "--multirun", *QUICK_PAPER]
    command += [f"tracker.tracking_uri={store}", *args]
    launch = subprocess.Popen(
        command,
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        # Python ignores Ctrl-C if it starts with SIGINT ignored (under `cmd &`, `timeout`)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert launch.stdout is not None
    lines = []
    for line in launch.stdout:
        lines.append(line)
        if sum(seen.startswith("artifacts: ") for seen in lines) == after:
            launch.send_signal(signal.SIGINT)
            break
    lines += launch.stdout.readlines()
    assert launch.wait(timeout=300) == 130, "the sweep was not interrupted"
    out = "".join(lines)
    # One line says what to do next; no traceback.
    assert "gaitbench: interrupted; resume=<run id>" in out and "Traceback" not in out
    return out


@pytest.mark.slow
def test_an_interrupted_sweep_resumed_runs_only_the_missing_jobs(cli, store, tmp_path):
    """A 6-job sweep interrupted after 3 jobs, launched again told to skip what finished:
    only the missing jobs run, and the archive of both parts equals that of the sweep run in
    one go."""
    jobs = ["optimizer=ga4,de,random", "seed=0,1"]
    whole = parent_of(multirun(cli, tmp_path, store, *jobs))
    first = parent_of(interrupted(tmp_path, store, jobs, after=3))
    args = ["archive", first, "--out", str(tmp_path / "first"), "--tracking-uri", store]
    assert cli(args, tmp_path).returncode == 0
    finished = pq.read_table(tmp_path / "first" / archive.RUNS).num_rows
    assert 1 <= finished < 6
    output = multirun(cli, tmp_path, store, *jobs, f"hydra.sweeper.skip_finished=[{first}]")
    assert output.count("skipped, finished already") == finished
    assert f"Launching {6 - finished} jobs" in output
    rest = parent_of(output)
    for name, targets in (("whole", [whole]), ("parts", [first, rest])):
        args = ["archive", *targets, "--out", str(tmp_path / name), "--tracking-uri", store]
        assert cli(args, tmp_path).returncode == 0
    assert comparable(tmp_path / "parts") == comparable(tmp_path / "whole")


# --- rescore: an archive's runs scored by their true value --------------------------------------

#: A true value of 2 held-out worlds at MuJoCo's 2 ms, cheap enough for a test.
TRUE_VALUE = ["sim.final_time_step=0.002", "final.worlds=2"]


@pytest.mark.slow
def test_rescore_gives_an_archived_run_the_true_value_it_would_have_had(
    cli, store, new_store, tmp_path
):
    """A run made without a true value, archived and rescored, carries exactly the true value
    the same run made with one logged; the report of the new archive ranks by it; the
    original archive is left as it was."""
    from mlflow.tracking import MlflowClient

    jobs = ["sim=mujoco", "optimizer=ga2,ga4", "seed=0"]
    parent = parent_of(multirun(cli, tmp_path, store, *jobs, "sim.final_time_step=null"))
    plain = tmp_path / "plain"
    archive_command.main([parent, "--out", str(plain), "--tracking-uri", store])
    before = archive.sha256(plain / archive.RUNS)
    rescored = tmp_path / "rescored"
    done = cli(["rescore", str(plain), "--out", str(rescored), *TRUE_VALUE], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "2 runs scored by their true value" in done.stdout

    with_true = new_store(tmp_path / "with_true")
    multirun(cli, tmp_path, with_true, *jobs, *TRUE_VALUE)
    client = MlflowClient(with_true)
    logged = {
        run.data.params["optimizer.name"]: run.data.metrics["true/fitness"]
        for run in client.search_runs([e.experiment_id for e in client.search_experiments()])
        if "true/fitness" in run.data.metrics
    }
    assert len(logged) == 2
    rows = pq.read_table(rescored / archive.RUNS).to_pylist()
    assert {r["optimizer"]: r["metrics.true/fitness"] for r in rows} == logged
    assert all(r["metrics.true/worlds"] == 2.0 for r in rows)
    assert archive.sha256(plain / archive.RUNS) == before
    manifest = json.loads((rescored / archive.MANIFEST).read_text())
    (step,) = manifest["rescored"]
    assert step["command"].startswith("python -m gaitbench rescore")
    assert step["versions"]["mujoco"]
    report.main([str(rescored), "--out", str(tmp_path / "report")])
    text = (tmp_path / "report" / "report.md").read_text()
    assert "Every ranking in this report is by the true value (`true/fitness`)" in text


def test_rescore_refuses_a_key_that_does_not_score(cli_here, tmp_path):
    done = cli_here(
        ["rescore", str(tmp_path), "--out", str(tmp_path / "x"), "optimizer=ga2"], tmp_path
    )
    assert done.returncode == 2
    assert done.stderr.strip() == (
        "gaitbench rescore: error: 'optimizer=ga2': give key=value of final.* or "
        "sim.final_time_step (the keys that say how a true value is scored)"
    )
