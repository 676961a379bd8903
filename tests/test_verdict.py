"""One verdict a reviewer accepts: one ranking value everywhere, protocols never pooled, one
declared family, a test behind every claim, power for the test that runs, intervals that stay
in range.

The sweeps are written through the real MLflow tracker (``log_tracked_run``: its lifecycle
hooks, a sqlite store, a real ``FinalCheck`` for the final re-evaluation) and read back as the
report reads them; the numbers expected are worked out here, not by the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from rich.console import Console

from gaitbench.analysis.benchmark_analysis import analyse
from gaitbench.analysis.data import ReportData, collect
from gaitbench.analysis.headline import answer_table, headline
from gaitbench.analysis.power import (
    detectable_effect,
    resampled_power,
    seeds_for_power,
    signed_rank_p,
)
from gaitbench.analysis.runtimes import success_interval
from gaitbench.analysis.significance import mcnemar, runtime_test, target_tests, wilcoxon_method
from gaitbench.analysis.stats import cohen_dz, rank_biserial, share_interval
from gaitbench.analysis.sweep_prose import first_generation_line
from gaitbench.analysis.verdict import verdict_paragraphs
from gaitbench.analysis.writer import write_report
from gaitbench.commands import report as report_command
from gaitbench.results import schema

SEEDS = range(6)
#: A target nobody reaches: no fixed-target test has anything to test, so the family holds the
#: one Wilcoxon pair alone and 6 seeds can reject (2/2^6 = 0.031 < 0.05).
UNREACHED = [5.0]


def _fitness(final: float) -> list[float]:
    """Three generations of two: 0.15 in generation 1, the best, ``final``, in the last."""
    return [0.15, 0.05, 0.2, 0.1, final - 0.1, final]


def _table(markdown: str, heading: str) -> dict[str, list[str]]:
    lines = markdown.split(heading, 1)[1].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    rows = {}
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        cells = [cell.strip().strip("*") for cell in line.strip("|").split(" | ")]
        rows[cells[0]] = cells
    return rows


def _data(uri: str, experiment: str) -> ReportData:
    from gaitbench.results.store import command_store

    return collect(command_store(None, uri), experiment)


@pytest.fixture(scope="module")
def store(tmp_path_factory, tracked_run):
    """Three experiments in one sqlite store, 2 optimisers x 6 seeds each, on the paper
    problem: ``faithful``: ga4 ahead as optimised on every seed (0.90 + s/100 against 0.80 +
    s/100), ga2 ahead at the final re-evaluation (0.70 against 0.50); ``true``: the same with
    a true value that puts ga4 ahead again (0.60 against 0.40); ``gaits``: ga2 and ga4 on
    two gait models, 3 seeds each."""
    folder = tmp_path_factory.mktemp("verdict")
    uri = f"sqlite:///{folder / 'mlflow.db'}"
    runs: dict[str, list[str]] = {"faithful": [], "true": [], "gaits": []}
    for experiment in ("faithful", "true"):
        for seed in SEEDS:
            for optimizer, optimised, faithful, true in (
                ("ga2", 0.80, 0.70, 0.40),
                ("ga4", 0.90, 0.50, 0.60),
            ):
                metrics = {schema.TRUE_FITNESS: true + seed / 100} if experiment == "true" else None
                runs[experiment].append(
                    tracked_run(
                        uri,
                        experiment,
                        folder / experiment,
                        optimizer=optimizer,
                        problem="paper",
                        targets=UNREACHED,
                        seed=seed,
                        fitness=_fitness(optimised + seed / 100),
                        pop=2,
                        chromosome=[0.5, 0.25],
                        gait="poly_tfs",
                        faithful=faithful + seed / 100,
                        metrics=metrics,
                    )
                )
    for gait in ("poly_tfs", "cpg"):
        for seed in range(3):
            for optimizer, final in (("ga2", 0.6), ("ga4", 0.7)):
                runs["gaits"].append(
                    tracked_run(
                        uri,
                        "gaits",
                        folder / f"gaits-{gait}",
                        optimizer=optimizer,
                        problem="paper",
                        targets=[0.1, 0.65],
                        seed=seed,
                        fitness=_fitness(final + (gait == "cpg") * 0.2),
                        pop=2,
                        chromosome=[0.5, 0.25],
                        gait=gait,
                    )
                )
    return uri, runs


class TestOneRanking:
    """The final re-evaluation's faithful value ranks every screen when the runs have it."""

    def test_every_screen_ranks_by_the_faithful_value(self, store, tmp_path):
        """ga4 leads as optimised, ga2 at the faithful step: Table 3, the paired test, the
        headline, the bold row and the count of changes all read the faithful value."""
        uri, _ = store
        data = _data(uri, "faithful")
        paths = write_report(data, tmp_path)
        markdown = paths["markdown"].read_text()
        assert (
            "Every ranking in this report is by the final re-evaluation's faithful value "
            "(`final/best_fitness`), with the value as optimised (`fitness/final_best`) beside "
            "it" in markdown
        )
        assert (
            "the order of the means changes on 1 of 1 protocols (1 of 1 pairs of optimisers "
            "swap) and the leader on 1" in markdown
        )
        # ga4 wins every seed as optimised, ga2 at the faithful step: the tested winner changes
        assert "The tested winner (paired Wilcoxon" in markdown
        assert "changes on 1 of 1 protocols." in markdown
        table3 = _table(markdown, "## Table 3")
        assert list(table3) == ["ga2", "ga4"]
        # faithful means 0.725 and 0.525; as optimised 0.825 and 0.925 beside them
        assert table3["ga2"][4] == "0.7250" and table3["ga2"][11] == "0.8250"
        assert table3["ga4"][4] == "0.5250" and table3["ga4"][11] == "0.9250"
        # ga2 better on all 6 seeds: exact p = 2/2^6, the family's only testable test
        assert "| **ga2** |" in markdown and "| **ga4** |" not in markdown
        tests = _table(markdown, "## Paired tests per problem")
        assert tests["paper"][1:3] == ["ga2", "ga4"] and tests["paper"][7] == "0.0312"
        assert markdown.split("\n")[2].startswith("**Verdict:** **ga2 wins** on **paper**")
        final = markdown.split("## Final re-evaluation at a faithful time step")[1]
        assert "Every ranking of this report is by `final/best_fitness`." in final
        assert paths["fig6"].is_file()

    def test_the_sweep_parent_ranks_alike(self, store, tmp_path):
        """The parent run's summary metrics and winner tag, computed by the core's sweep
        summary and logged by the MLflow plugin's hook, come from the same ranking."""
        from gaitbench_plugins.mlflow.connection import PARENT_ID_FILE
        from gaitbench_plugins.mlflow.sweep import gaitbench_sweep_summary
        from mlflow.tracking import MlflowClient
        from omegaconf import OmegaConf

        from gaitbench.sweep import summarise

        uri, runs = store
        client = MlflowClient(tracking_uri=uri)
        experiment = client.get_experiment_by_name("faithful").experiment_id
        parent = client.create_run(experiment).info.run_id
        for run_id in runs["faithful"]:
            client.set_tag(run_id, "mlflow.parentRunId", parent)
        client.set_tag(parent, "mlflow.runName", "sweep-x")
        (tmp_path / PARENT_ID_FILE).write_text(parent)
        config = OmegaConf.create(
            {
                "hydra": {"sweep": {"dir": str(tmp_path)}},
                "tracker": {"plugin": "mlflow", "tracking_uri": uri},
            }
        )
        summary = summarise(config, final=True)
        gaitbench_sweep_summary(config=config, summary=summary, final=True)
        answer = summary.answer
        logged = client.get_run(parent).data
        assert logged.tags["gaitbench.winner"] == "ga2"
        assert logged.tags["mlflow.runName"] == "sweep-x: ga2 wins on paper"
        assert logged.tags["gaitbench.ranked_by"] == schema.FAITHFUL_BEST_FITNESS
        mean = logged.metrics[schema.summary_metric("ga2", "final_best_fitness_mean")]
        assert mean == pytest.approx(0.725)
        optimised = logged.metrics[schema.summary_metric("ga4", "as_optimised_mean")]
        assert optimised == pytest.approx(0.925)
        for run_id in runs["faithful"]:
            client.delete_tag(run_id, "mlflow.parentRunId")
        console = Console(width=120, record=True)
        console.print(answer_table(answer))
        lines = console.export_text().splitlines()
        ga2 = next(line for line in lines if "ga2" in line)
        ga4 = next(line for line in lines if "ga4" in line)
        assert lines.index(ga2) < lines.index(ga4), "the table is not in the ranking's order"
        assert "ga2 (winner)" in ga2 and "0.725 ± " in ga2 and "0.825" in ga2
        assert "0 of 6" in ga2
        assert "ga2 wins: the paired tests separate it from every other optimiser" in lines[-1]

    def test_the_true_value_outranks_the_faithful_one(self, store):
        uri, _ = store
        data = _data(uri, "true")
        answer = headline(data, analyse(data))
        assert answer.key == schema.TRUE_FITNESS and answer.winner == "ga4"
        assert list(ReportData.of(data).groups()) == ["ga4", "ga2"]

    def test_a_value_only_some_runs_have_is_not_ranked_by(self, store):
        uri, _ = store
        data = _data(uri, "true")
        data.runs[0].final.pop(schema.TRUE_FITNESS)
        assert data.key == schema.FAITHFUL_BEST_FITNESS


class TestProtocols:
    """A sweep over two gait models is two protocols, never two repetitions of one optimiser."""

    def test_two_gait_models_are_two_sections(self, store, tmp_path):
        uri, _ = store
        markdown = write_report(_data(uri, "gaits"), tmp_path)["markdown"].read_text()
        assert "**paper [gait model poly_tfs]**: problem `paper`, gait model `poly_tfs`" in markdown
        assert "**paper [gait model cpg]**: problem `paper`, gait model `cpg`" in markdown
        assert "The 2 protocols are never pooled" in markdown
        paper = _table(
            markdown, "## Table 3: best fitness per optimiser (paper [gait model poly_tfs])"
        )
        other = _table(markdown, "## Table 3: best fitness per optimiser (paper [gait model cpg])")
        # 3 repetitions each, not 6; the Webots columns beside the paper's protocol alone
        assert {row[3] for row in [*paper.values(), *other.values()]} == {"3"}
        assert paper["ga2"][-2:] == ["0.501157", "10"]
        cpg = markdown.split("## Protocol paper [gait model cpg]")[1].split("## Fig. 5")[0]
        assert "(Webots)" not in cpg and "not the paper's protocol" in cpg
        tests = markdown.split("## Paired tests per problem")[1]
        assert "| paper [gait model cpg] | ga4 | ga2 | 3 |" in tests
        assert "| paper [gait model poly_tfs] | ga4 | ga2 | 3 |" in tests

    def test_generation_one_best_is_said(self, store, tmp_path):
        """Runs whose best gait is generation 1's say so (here none: all improved)."""
        uri, _ = store
        data = _data(uri, "gaits")
        assert first_generation_line(data) is None
        for record in data.runs:
            for row in record.evaluations:
                if row["generation"] == 1:
                    row["fitness"] = 2.0
        assert first_generation_line(data).startswith(
            "Every optimiser's best gait is the shared generation-1 best"
        )


class TestFamily:
    def test_the_default_family_spans_every_problem(self, store):
        """Two protocols of one pair each and a discriminating target: one family, Holm over
        all of its testable tests together."""
        uri, _ = store
        bench = analyse(_data(uri, "gaits"))
        tests = [*bench.comparisons, *bench.target_comparisons]
        assert {c.problem for c in bench.comparisons} == {
            "paper [gait model poly_tfs]",
            "paper [gait model cpg]",
        }
        assert bench.family_sizes == {"all": int(np.isfinite([t.p for t in tests]).sum())}
        assert "**Family:** every pairwise comparison this report makes" in bench.verdict
        assert f"{bench.family_sizes['all']} tests, Holm-corrected together" in bench.verdict

    def test_a_per_problem_family_is_asked_for_and_labelled(self, store, tmp_path, capsys):
        uri, _ = store
        from gaitbench.results.store import command_store

        out = tmp_path / "per-problem"
        report_command.main(
            ["gaits", "--out", str(out), "--family", "per-problem"], store=command_store(None, uri)
        )
        markdown = (out / "report.md").read_text()
        assert "**Family: per problem** (as asked): Holm within each problem's tests" in markdown
        assert "not corrected for the other problems" in markdown

    def test_an_unknown_family_is_one_line_and_exit_2(self, capsys):
        with pytest.raises(SystemExit) as exit_info:
            report_command.main(["anything", "--family", "suite"])
        assert exit_info.value.code == 2
        assert capsys.readouterr().err.splitlines() == [
            "gaitbench report: error: --family 'suite': allowed are 'all', 'per-problem'"
        ]


class TestFixedTarget:
    def test_a_target_reached_inside_generation_one_names_no_winner(self, store):
        """Target 0.1: every run's first evaluation (generation 1, 0.15) reaches it, so it is
        not tested; 0.65 only ga4 reaches on poly_tfs (3 seeds to 0: McNemar p = 0.25)."""
        uri, _ = store
        bench = analyse(_data(uri, "gaits"))
        statuses = {(s.problem, s.target): s for s in bench.statuses}
        poly = "paper [gait model poly_tfs]"
        assert statuses[(poly, 0.1)].first_generation_seeds == 3
        assert not statuses[(poly, 0.1)].discriminating and statuses[(poly, 0.65)].discriminating
        assert {t.target for t in bench.target_comparisons} == {0.65}
        (success,) = [
            t for t in bench.target_comparisons if t.problem == poly and t.test == "success"
        ]
        assert (success.better, success.a_better, success.b_better) == (("ga4", "ga2"), 3, 0)
        assert success.p == pytest.approx(0.25)
        assert f"On **{poly}**, target 0.1 discriminates nothing" in bench.verdict

    def test_non_discriminating_targets_are_marked(self):
        runtimes = {"a": np.array([[1.0, 5.0]] * 3), "b": np.array([[2.0, math.inf]] * 3)}
        first = {"a": np.full(3, 2.0), "b": np.full(3, 2.0)}
        statuses, tests = target_tests("p", [0.1, 0.9], runtimes, first, budget=6)
        assert [s.discriminating for s in statuses] == [False, True]
        assert {t.target for t in tests} == {0.9}
        text = verdict_paragraphs(statuses, tests, [], [], None, "", {"p": 0.05})
        assert "On **p**, target 0.1 discriminates nothing" in text
        assert "names no winner" in text

    def test_mcnemar_is_the_binomial_test_of_the_discordant_seeds(self):
        from scipy import stats

        a = [True, True, True, True, False, True, True]
        b = [False, False, False, True, False, False, True]
        assert mcnemar(a, b) == (4, 0, stats.binomtest(4, 4).pvalue)
        assert math.isnan(mcnemar([True], [True])[2])

    def test_runtimes_are_censored_at_the_budget(self):
        from scipy import stats

        a, b = [3, 4, math.inf, 2, 5], [6, math.inf, math.inf, 5, 6]
        sooner_a, sooner_b, p = runtime_test(a, b, budget=10)
        censored_a, censored_b = [3, 4, 11, 2, 5], [6, 11, 11, 5, 6]
        expected = stats.wilcoxon(
            censored_b, censored_a, zero_method="zsplit", method=stats.PermutationMethod()
        )
        assert (sooner_a, sooner_b) == (4, 0) and p == pytest.approx(expected.pvalue)


class TestPower:
    """Power of the Wilcoxon test simulated from the observed differences, against the two
    cases where the normal-shift d_z model misleads."""

    #: GA-2 and GA-3's best fitness on the paper problem, seeds 0-14, Drake 8 ms
    #: (docs/results/suite_paper/ioh, rounded to 6 digits).
    GA2 = [0.9713, 0.889309, 0.850592, 0.95817, 0.965195, 0.995915, 0.929897, 0.986386]
    GA2 += [0.981032, 0.973391, 0.953812, 0.972609, 0.949791, 0.989268, 0.936561]
    GA3 = [0.995875, 0.649483, 0.655674, 0.879718, 0.579949, 0.903622, 0.857187, 0.932525]
    GA3 += [0.919974, 0.950293, 0.913377, 0.879743, 0.936475, 0.906023, 0.954607]

    def test_exact_p_with_ties_equals_scipys_permutation(self):
        from scipy import stats

        for d in ([0.1, 0.1, -0.2, 0.0, 0.3], [1, 1, 1, -1, 2, 2, 0, 0], [0.5, -0.5, 0.25]):
            expected = stats.wilcoxon(d, zero_method="zsplit", method=stats.PermutationMethod())
            assert signed_rank_p(d) == pytest.approx(expected.pvalue)

    def test_ga2_over_ga3_is_detected_though_d_z_says_it_cannot_be(self):
        """d_z 0.86 is below the 1.13 the normal-shift model says 15 seeds detect at α/10,
        yet the test rejects (p_Holm 0.0085 over 10 pairs); resampled power says 0.87."""
        from scipy import stats

        a, b = np.array(self.GA2), np.array(self.GA3)
        level = 0.05 / 10
        assert cohen_dz(a, b) == pytest.approx(0.864, abs=1e-3)
        assert rank_biserial(a, b) == pytest.approx(0.9)
        assert detectable_effect(15, level, simulations=500) > 1.1
        p = stats.wilcoxon(a, b, zero_method="zsplit", method=wilcoxon_method(a - b)).pvalue
        assert 10 * p == pytest.approx(0.0085, abs=1e-4)
        assert resampled_power(a - b, 15, level) > 0.8

    def test_a_skewed_win_on_every_seed_is_certain(self):
        """All 15 differences positive, one large: d_z 0.45 is "undetectable" by the normal
        model, but every resample is all positive, so p = 2/2^15 every time."""
        d = np.array([1, 2, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 30, 250, 400]) / 1000
        level = 0.05 / 84
        assert cohen_dz(d, np.zeros(15)) < detectable_effect(15, level, simulations=500)
        assert resampled_power(d, 15, level) == 1.0
        assert signed_rank_p(d) == pytest.approx(2 / 2**15)

    def test_centred_differences_reject_at_about_alpha(self):
        d = np.random.default_rng(4).normal(size=15)
        assert resampled_power(d - np.median(d), 15, 0.05) < 0.15

    def test_seeds_for_power_grow_as_the_effect_shrinks(self):
        noisy = np.array([0.3, -0.1, 0.2, 0.1, -0.05, 0.15])
        assert seeds_for_power(noisy, 0.05) < seeds_for_power(noisy - 0.05, 0.05)


class TestIntervals:
    def test_clopper_pearson_for_fifteen_of_fifteen(self):
        low, high = success_interval([1.0] * 15)
        assert (round(low, 2), high) == (0.78, 1.0)
        low, high = success_interval([math.inf] * 15)
        assert low == 0.0 and round(high, 2) == 0.22

    def test_a_share_interval_stays_inside_zero_to_one(self):
        mean, low, high = share_interval([1.0, 1.0, 0.625, 0.0])
        assert mean == pytest.approx(0.65625) and 0.0 <= low <= mean <= high <= 1.0
        assert all(math.isnan(bound) for bound in share_interval([0.5])[1:])
