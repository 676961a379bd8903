"""The commands read runs through the run store and give what they gave when they read MLflow
directly: a fixed tiny Drake sweep, then report, replay, crosscheck and export, compared with
the outputs of the code before the run store (commit 6ae64d6; its random-search entries
recaptured after random search got a stream of its own, which changes its draws; the report
recaptured when it gained its verdict line, protocol warning, bold best row, shorter Table 3
headers and the sentence for an empty goal ECDF, a diff of exactly those; then again for the
bounds table and the final re-evaluation section, only those added; the replay line rounded
to the millimetre and 4 decimals of fitness, its exact values checked by replay itself; then for
the one ranking value, the declared family, the fixed-target tests, the resampled power and the
protocol lines of tests/test_verdict.py; then for the true value, which the runs log instead of
the final/* metrics and which this sweep's report ranks by), stored in
``fixtures/house_store_expected.json``. Volatile parts are left out: run ids, the store's
path, wall times."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import re
from pathlib import Path

import pytest

FIXTURE = Path(__file__).parent / "fixtures" / "house_store_expected.json"
EXPECTED = json.loads(FIXTURE.read_text())


def _report_sections(markdown: str) -> str:
    """The report without its title (the date), its sweep paragraph (store, ids, sweep time)
    and its wall times."""
    lines = markdown.split("\n")[1:]
    body = "\n".join(line for line in lines if not line.startswith("Sweep `"))
    return body.split("## Wall time", 1)[0]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """GA-4 and random search, 8 evaluations of 1 s each, one process, one sqlite store."""
    from mlflow.tracking import MlflowClient

    from gaitbench.config import compose
    from gaitbench.run import run

    work = tmp_path_factory.mktemp("house")
    uri = f"sqlite:///{work}/mlflow.db"
    for optimizer in ("ga4", "random"):
        overrides = [
            f"optimizer={optimizer}",
            "optimizer.pop_size=4",
            "budget.evaluations=8",
            "sim.max_seconds=1.0",
            "evaluator=serial",
            f"tracker.tracking_uri={uri}",
            "tracker.experiment=equiv",
            f"output_dir={work}/{optimizer}",
        ]
        run(compose(overrides))
    client = MlflowClient(uri)
    experiment = client.get_experiment_by_name("equiv").experiment_id
    runs = {r.data.tags["optimizer"]: r.info.run_id for r in client.search_runs([experiment])}
    return work, uri, client, runs


@pytest.mark.slow
def test_run_files_are_the_ones_written_before(sweep):
    work, _, _, _ = sweep
    best = json.loads((work / "ga4" / "best_chromosome.json").read_text())
    best["evaluation"].pop("wall_seconds")
    assert best == EXPECTED["best_chromosome"]
    with open(work / "ga4" / "evaluations.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        row.pop("wall_seconds")
    assert rows == EXPECTED["evaluations"]


@pytest.mark.slow
def test_report_is_the_one_made_before(sweep):
    from gaitbench.commands import report

    work, uri, _, _ = sweep
    report.main(["equiv", "--tracking-uri", uri, "--out", str(work / "report")])
    markdown = (work / "report" / "report.md").read_text()
    assert _report_sections(markdown) == EXPECTED["report_md"]


@pytest.mark.slow
def test_replay_is_the_one_made_before(sweep):
    from gaitbench.commands import replay

    work, uri, _, runs = sweep
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        replay.main([runs["ga4"], "--tracking-uri", uri, "--out", str(work / "replay")])
    assert re.search(r"Replayed run \S+: (.*)", printed.getvalue())[1] == EXPECTED["replay_line"]
    assert "Outcome identical to the logged evaluation" in printed.getvalue()
    files = {"replay.html", "filmstrip.png", "torso_path.png", "joints.png"}
    assert {p.name for p in (work / "replay").iterdir()} == files


@pytest.mark.slow
def test_crosscheck_and_export_are_the_ones_made_before(sweep):
    from gaitbench.commands import crosscheck, export

    work, uri, client, runs = sweep
    crosscheck.main([runs["ga4"], "sim=mujoco", "--tracking-uri", uri])
    metrics = client.get_run(runs["ga4"]).data.metrics
    logged = {k: v for k, v in metrics.items() if k.startswith("crosscheck_")}
    assert logged == EXPECTED["crosscheck"]
    export.main(["equiv", "--tracking-uri", uri, "--out", str(work / "ioh")])
    dats = {str(p.relative_to(work / "ioh")): p.read_text() for p in (work / "ioh").rglob("*.dat")}
    assert dats == EXPECTED["ioh"]


def test_a_simulator_without_a_recorder_has_no_replay_in_one_line(tmp_path, capsys):
    """A run on an engine that cannot record: ``replay`` says so and exits 2."""
    from omegaconf import OmegaConf

    from gaitbench.commands import replay
    from gaitbench.config import compose
    from gaitbench.results.memory import MemoryRun, MemoryRunStore

    cfg = compose(["sim=mujoco"])
    best = {"fitness": 0.0, "genes": {}, "evaluation": {}}
    store = MemoryRunStore(
        [
            MemoryRun(
                "mujoco-run",
                "gaitbench",
                artifacts={
                    "config.yaml": OmegaConf.to_yaml(cfg).encode(),
                    "best_chromosome.json": json.dumps(best).encode(),
                },
            )
        ]
    )
    with pytest.raises(SystemExit) as exit_info:
        replay.main(["mujoco-run", "--out", str(tmp_path)], store=store)
    assert exit_info.value.code == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "gaitbench replay: error: sim=mujoco cannot record an episode, so it has no replay; "
        "sims that can: drake"
    ]
