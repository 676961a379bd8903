"""The comparison report: Eq. 4, Holm, Vargha–Delaney A, and whole reports from a run store.

The synthetic sweeps are :class:`RunRecord` s (their evaluations written to and read back from
``evaluations.csv`` with the schema's own writer and parser) in an in-memory run store, which
the report reads through the same interface as the MLflow store.
"""

from __future__ import annotations

import csv
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitbench import versions
from gaitbench.analysis.data import collect
from gaitbench.analysis.stats import (
    confidence_interval,
    ecdf,
    first_generation_reaching,
    holm,
    median_iqr,
    vargha_delaney_a,
)
from gaitbench.analysis.writer import write_report
from gaitbench.commands import report
from gaitbench.evaluation import Evaluation
from gaitbench.results import schema
from gaitbench.results.artifacts import write_evaluations
from gaitbench.results.memory import MemoryRun, MemoryRunStore
from gaitbench.results.schema import RunRecord
from gaitbench.results.store import StoreError

#: Best-so-far fitness per generation of each synthetic run: (optimizer, seed) -> curve.
CURVES = {
    ("ga1", 0): [0.10, 0.20, 0.30],
    ("ga1", 1): [0.20, 0.20, 0.25],
    ("ga4", 0): [0.30, 0.62, 0.70],
    ("ga4", 1): [0.40, 0.60, 0.90],
}
POP = 4


# --- statistics -------------------------------------------------------------------------------


class TestConfidenceInterval:
    def test_small_sample_uses_t(self):
        """n = 5 < 30: t(0.975, 4) = 2.776445 from the t table; σ has ddof = 1."""
        mean, half = confidence_interval([1, 2, 3, 4, 5])
        assert mean == 3
        assert half == pytest.approx(2.776445 * math.sqrt(2.5) / math.sqrt(5), abs=1e-6)

    def test_two_values_use_t_with_one_degree_of_freedom(self):
        mean, half = confidence_interval([0.7, 0.9])
        assert mean == pytest.approx(0.8)
        assert half == pytest.approx(12.706205 * 0.1414214 / math.sqrt(2), abs=1e-5)

    def test_large_sample_uses_z(self):
        """n = 30 ≥ 30: z(0.975) = 1.959964 from the z table."""
        values = np.arange(30, dtype=float)
        mean, half = confidence_interval(values)
        assert mean == pytest.approx(14.5)
        sd = math.sqrt(sum((v - 14.5) ** 2 for v in values) / 29)
        assert half == pytest.approx(1.959964 * sd / math.sqrt(30), abs=1e-6)

    def test_alpha_changes_the_quantile(self):
        """α = 0.10 with n = 5: t(0.95, 4) = 2.131847."""
        _, half = confidence_interval([1, 2, 3, 4, 5], alpha=0.10)
        assert half == pytest.approx(2.131847 * math.sqrt(0.5), abs=1e-6)

    def test_one_value_has_no_interval(self):
        mean, half = confidence_interval([0.4])
        assert mean == 0.4 and math.isnan(half)


def test_median_iqr():
    assert median_iqr([1, 2, 3, 4, 5]) == (3.0, 2.0, 4.0)


def test_holm_worked_example():
    """m = 4: sorted 0.005·4 = 0.02, 0.01·3 = 0.03, 0.03·2 = 0.06, max(0.04·1, 0.06) = 0.06."""
    adjusted = holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(adjusted, [0.03, 0.06, 0.06, 0.02])


def test_holm_caps_at_one_and_skips_nan():
    adjusted = holm([0.5, math.nan, 0.8])
    assert adjusted[0] == 1.0 and adjusted[2] == 1.0 and math.isnan(adjusted[1])


def test_holm_gives_tied_p_values_one_adjusted_value():
    """Tied at the smallest, both take 3 · 0.01 whichever is sorted first."""
    np.testing.assert_allclose(holm([0.04, 0.01, 0.01]), [0.04, 0.03, 0.03])
    assert holm([]).size == 0


class TestVarghaDelaney:
    def test_identical_samples_are_even(self):
        assert vargha_delaney_a([1, 2, 3], [1, 2, 3]) == 0.5

    def test_complete_dominance(self):
        assert vargha_delaney_a([4, 5, 6], [1, 2, 3]) == 1.0
        assert vargha_delaney_a([1, 2, 3], [4, 5, 6]) == 0.0

    def test_ties_count_half(self):
        """Pairs: (2>1), (2=2), (3>1), (3>2) -> (3 + 0.5) / 4."""
        assert vargha_delaney_a([2, 3], [1, 2]) == pytest.approx(0.875)

    def test_nan_or_an_empty_sample_gives_nan(self):
        """A missing value is not counted as a loss: the effect is unknown."""
        assert math.isnan(vargha_delaney_a([1, math.nan], [0, 1]))
        assert math.isnan(vargha_delaney_a([], [1, 2]))


def test_first_generation_reaching():
    assert first_generation_reaching([0.3, 0.59, 0.6, 0.7], 0.6) == 3
    assert first_generation_reaching([0.61], 0.6) == 1
    assert first_generation_reaching([0.1, 0.5], 0.6) is None


def test_first_goal_and_ecdf():
    rows = [
        {"chromosome_id": 2, "termination": "goal"},
        {"chromosome_id": 0, "termination": "fell"},
        {"chromosome_id": 1, "termination": "timeout"},
    ]
    assert schema.first_goal_evaluation(rows) == 3
    assert schema.first_goal_evaluation(rows[1:]) == math.inf
    np.testing.assert_allclose(ecdf([3, math.inf], [0, 2, 3, 10]), [0, 0, 0.5, 0.5])


# --- a synthetic sweep in an in-memory run store -----------------------------------------------


def _evaluations(curve: list[float], seed: int, folder: Path) -> list[dict]:
    """POP evaluations per generation; one holds the best so far, a goal when ≥ 0.6; written
    to evaluations.csv and read back as a store reads it."""
    evaluations = []
    for generation, best in enumerate(curve, start=1):
        for slot in range(POP):
            star = slot == (generation + seed) % POP
            fitness = best if star else best - 0.05 * (slot + 1)
            goal = star and fitness >= 0.6
            evaluations.append(
                Evaluation(
                    fitness=fitness,
                    termination="goal" if goal else ("timeout" if slot % 2 else "fell"),
                    distance=1.7 * fitness,
                    lateral_drift=0.01 * slot,
                    sim_seconds=9.0 if goal else 15.0,
                    wall_seconds=2.0,
                    goal_time=9.0 if goal else None,
                    tracking_rms=0.02,
                    generation=generation,
                    chromosome_id=len(evaluations),
                )
            )
    folder.mkdir(parents=True)
    table = write_evaluations(
        [schema.evaluation_row(e) for e in evaluations], folder / schema.EVALUATIONS
    )
    with open(table, newline="") as handle:
        return [schema.parse_row(row) for row in csv.DictReader(handle)]


def _job(experiment: str, parent: str | None, name: str, seed: int, folder: Path) -> MemoryRun:
    curve = CURVES[(name, seed)]
    run_id = f"{experiment}-{name}-{seed}"
    rows = _evaluations(curve, seed, folder / run_id)
    best_row = max(rows, key=lambda r: r["fitness"])
    generations = np.arange(1, len(curve) + 1)
    best = np.array(curve, dtype=float)
    record = RunRecord(
        run_id=run_id,
        optimizer=name,
        seed=str(seed),
        fitness="salehi2018_forward",
        sim="drake",
        pop_size=str(POP),
        generations=str(len(curve)),
        commit="0123456789abcdef",
        final={
            schema.FINAL_BEST: curve[-1],
            schema.DISTANCE: best_row["distance"],
            schema.SPEED: best_row["speed"],
            schema.LATERAL_DRIFT: best_row["lateral_drift"],
            schema.GOAL_TIME: best_row["goal_time"],
            schema.EVALUATIONS_REQUESTED: float(POP * len(curve)),
            schema.EPISODES_SIMULATED: float(POP * len(curve)),
            schema.RUN_SECONDS: 30.0,
            schema.EPISODE_SECONDS: 24.0,
        },
        curves={
            schema.BEST: best,
            schema.MAX: best,
            schema.MEAN: best - 0.1,
            schema.MIN: best - 0.2,
        },
        anytime=((POP * generations).astype(float), best),
        evaluations=rows,
        start_ms=1_000 * seed,
        end_ms=1_000 * seed + 30_000,
        params={"optimizer.pop_size": str(POP), "optimizer.generations": str(len(curve))},
        tags={"optimizer": name, "seed": str(seed), "sim": "drake"},
    )
    return MemoryRun(run_id, experiment, record, parent=parent)


def _experiment(store: MemoryRunStore, name: str, folder: Path, nested: bool):
    """2 optimisers x 2 seeds x 3 generations and one killed job, nested under a parent or not."""
    parent = None
    if nested:
        parent = store.add(MemoryRun(f"{name}-sweep", name, end_ms=40_000)).run_id
    for optimizer, seed in CURVES:
        store.add(_job(name, parent, optimizer, seed, folder / "files" / name))
    killed = _job(name, parent, "ga1", 0, folder / "killed" / name)
    killed.run_id = killed.record.run_id = f"{name}-killed"
    killed.status = "KILLED"
    store.add(killed)
    return parent, killed.run_id


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """One in-memory store with two experiments: ``gaitbench`` holds a multirun (parent +
    children), ``loose`` top-level runs."""
    folder = tmp_path_factory.mktemp("sweep")
    store = MemoryRunStore()
    parent, killed = _experiment(store, "gaitbench", folder, nested=True)
    _experiment(store, "loose", folder, nested=False)
    return folder, store, parent, killed


def _table_rows(markdown: str, heading: str) -> dict[str, list[str]]:
    """The rows of the first table after ``heading``, keyed by their first cell (a bold row's
    cells without their ``**``)."""
    lines = markdown.split(heading, 1)[1].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    rows: dict[str, list[str]] = {}
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        cells = [
            cell.strip().removeprefix("**").removesuffix("**") for cell in line[1:-1].split(" | ")
        ]
        rows[cells[0]] = cells
    return rows


def _recomputed(store: MemoryRunStore, parent: str) -> dict[str, dict]:
    """Table 3 numbers straight from the stored runs, without the report's code."""
    from scipy import stats

    by_optimizer: dict[str, list[RunRecord]] = {}
    for run in store.runs.values():
        if run.parent == parent and run.status == "FINISHED":
            by_optimizer.setdefault(run.record.optimizer, []).append(run.record)
    expected = {}
    for name, records in by_optimizer.items():
        finals = np.array([r.final[schema.FINAL_BEST] for r in records])
        n = finals.size
        half = stats.t.ppf(0.975, n - 1) * finals.std(ddof=1) / math.sqrt(n)
        mean_curve = np.mean([r.curves[schema.BEST] for r in records], axis=0)
        reached = [g for g, v in enumerate(mean_curve, start=1) if v >= 0.6]
        expected[name] = {
            "mean": f"{finals.mean():.4f}",
            "half": f"{half:.4f}",
            "median": f"{np.median(finals):.4f}",
            "reaching": str(reached[0]) if reached else "–",
            "pop": records[0].params["optimizer.pop_size"],
            "generations": records[0].params["optimizer.generations"],
        }
    return expected


@pytest.fixture(scope="module")
def made(sweep, tmp_path_factory):
    """The report of the synthetic sweep, made through the command's entry point."""
    _, store, parent, _ = sweep
    out = tmp_path_factory.mktemp("report")
    report.main([parent, "--out", str(out)], store=store)
    return out, store, parent


class TestFullReport:
    def test_table3_matches_the_runs(self, made):
        out, store, parent = made
        rows = _table_rows((out / "report.md").read_text(), "## Table 3")
        expected = _recomputed(store, parent)
        assert set(rows) == set(expected) == {"ga1", "ga4"}
        for name, want in expected.items():
            row = rows[name]
            assert row[1:4] == [want["pop"], want["generations"], "2"]
            assert row[4] == want["mean"]
            assert row[5] == want["half"]
            assert row[7] == want["median"]
            assert row[9] == want["reaching"]
        assert rows["ga4"][9] == "2" and rows["ga1"][9] == "–"
        # 0.6 x the best mean final fitness (ga4: 0.8) = 0.48; ga4's mean curve is 0.35, 0.61
        assert rows["ga4"][10] == "2" and rows["ga1"][10] == "–"
        assert rows["ga4"][11:] == ["0.832135", "8"]
        assert rows["ga1"][11:] == ["0.353547", "–"]
        # ga4 has the best mean but 2 seeds cannot separate it: no row is bold; the verdict
        # comes first.
        text = (out / "report.md").read_text()
        assert "| **ga4** |" not in text and "| **ga1** |" not in text
        assert "No row is bold: the paired tests separate no optimiser" in text
        assert text.split("\n")[2].startswith("**Verdict:**")

    def test_figures_and_html_exist(self, made):
        out, _, _ = made
        for name in (
            "fig5_convergence",
            "fig6_best_fitness",
            "anytime",
            "ecdf_goal",
            "generation_distributions",
        ):
            figure = out / "figures" / f"{name}.png"
            assert figure.is_file() and figure.read_bytes()[:4] == b"\x89PNG"
            assert f"figures/{name}.png" in (out / "report.md").read_text()
        page = (out / "report.html").read_text()
        # and the benchmark section's runtime ECDF and anytime curves per problem (two
        # optimisers: no Friedman test, so no critical-difference diagram)
        assert "Table 3" in page and page.count("data:image/png;base64,") == 7

    def test_report_is_logged_to_the_parent(self, made):
        _, store, parent = made
        logged = set(store.runs[parent].artifacts)
        assert {"report/report.md", "report/report.html"} <= logged
        assert "report/figures/fig5_convergence.png" in logged

    def test_beyond_the_paper(self, made):
        """Goals: ga4 reaches 170 cm in generation 2 of both seeds, at evaluations 7 and 8."""
        out, _, _ = made
        markdown = (out / "report.md").read_text()
        goals = _table_rows(markdown, "## Reaching 170 cm")
        assert goals["ga4"][1:] == ["2/2", "7.5", "7"]
        assert goals["ga1"][1:] == ["0/2", "–", "–"]
        # one paired test per pair, in the family; no second, unpaired table of the same pairs
        tests = _table_rows(markdown, "## Paired tests per problem")
        assert tests["salehi2018_forward"][1:4] == ["ga4", "ga1", "2"]
        assert "Mann–Whitney" not in markdown
        assert "Left out because they did not finish" in markdown and "KILLED" in markdown
        assert "## Wall time" in markdown


def test_collect_groups_and_skips(sweep):
    folder, store, parent, killed = sweep
    data = collect(store, parent)
    assert list(data.groups()) == ["ga4", "ga1"]  # by the ranked mean, best first
    assert [r.seed for r in data.groups()["ga4"]] == ["0", "1"]
    assert data.skipped == [(killed, "KILLED")]
    assert data.parent_id == parent
    np.testing.assert_allclose(data.groups()["ga4"][1].curves[schema.BEST], CURVES[("ga4", 1)])


def test_experiment_of_top_level_runs(sweep, tmp_path):
    """An experiment name reports its top-level job runs and logs nothing back."""
    _, store, _, _ = sweep
    data = collect(store, "loose")
    assert data.parent_id is None and len(data.runs) == 4 and len(data.skipped) == 1
    paths = write_report(data, tmp_path / "out")
    assert paths["markdown"].is_file() and paths["html"].is_file()


def test_speed_preset_adds_best_speeds(sweep, tmp_path):
    """With the speed fitness: each optimiser's best speed, and the paper flagged incomparable."""
    _, store, parent, _ = sweep
    data = collect(store, parent)
    for record in data.runs:
        record.fitness = "speed"
    markdown = write_report(data, tmp_path)["markdown"].read_text()
    speeds = _table_rows(markdown, "## Best walking speed")
    fastest = max(r.metric(schema.SPEED) for r in data.groups()["ga4"])
    assert speeds["ga4"][1] == f"{fastest:.3f}"
    assert "not the paper's protocol" in markdown and "(Webots)" not in markdown


def test_versions_are_printed_and_a_mixed_pairing_is_named(sweep, tmp_path):
    """The report lists the versions its runs recorded; one run under another MuJoCo gets one
    warning line that names it, and a sweep of another commit alone gets none."""
    _, store, parent, _ = sweep
    data = collect(store, parent)
    made = {"python": "3.11.7", "numpy": "2.4.6", "drake": "1.51.1", "mujoco": "4.0.1"}
    for i, record in enumerate(data.runs):
        record.tags.update(versions.as_tags({**made, "gaitbench.commit": f"c{i}"}))
    markdown = write_report(data, tmp_path / "same")["markdown"].read_text()
    assert "Versions: drake 1.51.1, " in markdown and "mujoco 4.0.1" in markdown
    assert "different versions" not in markdown
    data.runs[0].tags[versions.TAG_PREFIX + "mujoco"] = "4.2.0"
    markdown = write_report(data, tmp_path / "mixed")["markdown"].read_text()
    (line,) = [line for line in markdown.splitlines() if "different versions" in line]
    assert "mujoco 4.0.1 / 4.2.0" in line and "numpy" not in line


def test_crosscheck_gap_per_optimiser(sweep, tmp_path):
    """Cross-checked runs get a table of the transfer gap per optimiser, from their metrics."""
    _, store, parent, _ = sweep
    data = collect(store, parent)
    assert "Cross-simulator check" not in write_report(data, tmp_path)["markdown"].read_text()
    ga4 = data.groups()["ga4"]
    for index, record in enumerate(ga4):
        record.final.update(
            {
                f"crosscheck_{record.sim}_fitness": 0.9,
                "crosscheck_mujoco_fitness": 0.5 + 0.2 * index,
                "crosscheck_mujoco_fell": float(index == 0),
                "crosscheck_fitness_gap": -0.4 + 0.2 * index,
            }
        )
    markdown = write_report(data, tmp_path)["markdown"].read_text()
    rows = _table_rows(markdown, "## Cross-simulator check")
    gaps = [-0.4 + 0.2 * i for i in range(len(ga4))]
    mean, half = confidence_interval(gaps)
    assert rows["ga4"][1] == f"{len(ga4)}/{len(ga4)}" and rows["ga4"][2] == "mujoco"
    assert rows["ga4"][5].startswith(f"{mean:.3f}")
    assert rows["ga4"][6] == f"{len(ga4) - 1}/{len(ga4)}"
    assert rows["ga1"][1] == f"0/{len(data.groups()['ga1'])}"


def test_final_reevaluation_ranks_by_the_faithful_step_when_the_steps_disagree(sweep, tmp_path):
    """ga4 leads at the run's step (0.80 against 0.275) but ga1 at the final step (0.6 against
    0.2): the table lists ga1 first with both ranks, and the prose says which ranking holds."""
    from dataclasses import replace

    _, store, parent, _ = sweep
    data = collect(store, parent)
    faithful = {"ga1": 0.6, "ga4": 0.2}
    runs = []
    for record in data.runs:
        value = faithful[record.optimizer]
        final = {
            **record.final,
            schema.FINAL_TIME_STEP: 0.002,
            schema.FAITHFUL_BEST_FITNESS: value,
            schema.FAITHFUL_GAP: value - record.final[schema.FINAL_BEST],
        }
        runs.append(
            replace(record, final=final, params={**record.params, "sim.time_step": "0.008"})
        )
    markdown = write_report(replace(data, runs=runs), tmp_path)["markdown"].read_text()
    heading = "## Final re-evaluation at a faithful time step"
    rows = _table_rows(markdown, heading)
    assert list(rows) == ["ga1", "ga4"]
    assert rows["ga1"][1:3] == ["2/2", "8 / 2"]
    assert rows["ga1"][4] == "0.600 ± 0.000" and rows["ga1"][6:] == ["2", "1"]
    assert rows["ga4"][3].startswith("0.800") and rows["ga4"][6:] == ["1", "2"]
    prose = markdown.split(heading)[1]
    assert "at the run's step ga4 > ga1, at the final step ga1 > ga4" in prose
    assert heading not in write_report(data, tmp_path / "plain")["markdown"].read_text()


def test_experiment_of_sweeps_names_their_parents(sweep):
    _, store, parent, _ = sweep
    with pytest.raises(StoreError, match=parent):
        collect(store, "gaitbench")


def test_sweep_without_children_is_an_error(sweep):
    _, store, _, _ = sweep
    empty = store.add(MemoryRun("empty-sweep", "loose")).run_id
    with pytest.raises(StoreError, match="has no child runs"):
        collect(store, empty)
    del store.runs[empty]


def test_unknown_target_exits_2(sweep, capsys):
    _, store, _, _ = sweep
    with pytest.raises(SystemExit) as exit_info:
        report.main(["nosuchid"], store=store)
    assert exit_info.value.code == 2
    assert "'nosuchid' is neither a run id nor an experiment name" in capsys.readouterr().err


def test_sweeps_pair_across_reports_by_problem_and_seed(tmp_path, capsys):
    """A later sweep of another optimiser on the same seeds: one report over both pairs its
    runs with the first sweep's, is logged back to both parents, and the same run twice is
    refused in one line."""
    store = MemoryRunStore()
    parent, _ = _experiment(store, "gaitbench", tmp_path, nested=True)
    later = store.add(MemoryRun("later-sweep", "gaitbench", end_ms=40_000)).run_id
    for seed in (0, 1):
        job = _job("gaitbench", later, "ga4", seed, tmp_path / "files" / "later")
        job.run_id = job.record.run_id = f"later-ga2-{seed}"
        job.record.optimizer = job.record.tags["optimizer"] = "ga2"
        store.add(job)
    report.main([parent, later, "--out", str(tmp_path / "both")], store=store)
    markdown = (tmp_path / "both" / "report.md").read_text()
    assert set(_table_rows(markdown, "## Table 3")) == {"ga1", "ga2", "ga4"}
    # ga2 (the later sweep) against ga1 (the first), paired on both seeds.
    assert re.search(r"\| (ga1 \| ga2|ga2 \| ga1) \| 2 \|", markdown)
    for run_id in (parent, later):
        assert any(name.startswith("report/") for name in store.runs[run_id].artifacts)
    with pytest.raises(SystemExit) as exit_info:
        report.main([later, later], store=store)
    assert exit_info.value.code == 2
    assert "are both ga2 seed 0" in capsys.readouterr().err


def _cli(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    return subprocess.run(
        [sys.executable, "-m", "gaitbench", "report", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_cli_bad_run_id(tmp_path):
    """The default store is ./mlflow.db; a bad id is one clear line, exit 2, no traceback."""
    from mlflow.tracking import MlflowClient

    MlflowClient(tracking_uri=f"sqlite:///{tmp_path}/mlflow.db").search_experiments()
    result = _cli(["nosuchid"], tmp_path)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    errors = [line for line in result.stderr.splitlines() if "error" in line.lower()]
    assert errors == [
        "gaitbench report: error: 'nosuchid' is neither a run id nor an experiment name "
        "in this store"
    ]


def test_cli_missing_store_creates_nothing(tmp_path):
    result = _cli(["nosuchid"], tmp_path)
    assert result.returncode == 2
    assert "no MLflow store at" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "mlflow.db").exists()


def test_help_is_fast_and_light():
    """--help must not import mlflow, matplotlib or scipy."""
    code = (
        "import sys; from gaitbench.commands import report\n"
        "try:\n    report.main(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = [m for m in ('mlflow', 'matplotlib', 'scipy') if m in sys.modules]\n"
        "assert not heavy, heavy"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "parent run id" in result.stdout
