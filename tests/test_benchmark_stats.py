"""The benchmark section: runtimes, ERT, runtime ECDF, paired tests, power and the verdict.

The sweep is written through the real MLflow tracker (its lifecycle hooks, a sqlite store) and
read back with the report's ``collect``; the expected numbers are worked by hand below from
the fitness sequences, never by the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaitbench.analysis import protocol_tables
from gaitbench.analysis import stats as report_stats
from gaitbench.analysis.benchmark_analysis import analyse
from gaitbench.analysis.data import ReportData, collect
from gaitbench.analysis.paper import PAPER_TABLE3
from gaitbench.analysis.power import (
    detectable_effect,
    min_attainable_p,
    seeds_needed,
    wilcoxon_power,
)
from gaitbench.analysis.runs import problem_run
from gaitbench.analysis.runtimes import ecdf_area, ert, ert_interval, runtimes
from gaitbench.analysis.stats import rank_biserial
from gaitbench.analysis.writer import write_report
from gaitbench.results import schema
from gaitbench.results.schema import RunRecord

TARGETS = {"paper": [0.2, 0.4, 0.6, 0.8, 0.95], "wide": [0.1, 0.3]}
POP = 2
#: (optimizer, problem, seed) -> fitness of evaluations 1..6 (3 generations of 2).
FITNESS = {
    ("ga4", "paper", 0): [0.1, 0.3, 0.2, 0.5, 0.7, 0.6],
    ("ga4", "paper", 1): [0.2, 0.1, 0.4, 0.4, 0.9, 0.3],
    ("ga4", "paper", 2): [0.0, 0.1, 0.1, 0.3, 0.3, 0.45],
    ("ga1", "paper", 0): [0.1, 0.1, 0.1, 0.1, 0.15, 0.25],
    ("ga1", "paper", 1): [0.05, 0.1, 0.2, 0.2, 0.2, 0.2],
    ("ga1", "paper", 2): [0.0, 0.0, 0.1, 0.1, 0.1, 0.1],
    ("cmaes", "paper", 0): [0.3, 0.1, 0.65, 0.2, 0.2, 0.2],
    ("cmaes", "paper", 1): [0.1, 0.1, 0.1, 0.1, 0.1, 0.96],
    ("cmaes", "paper", 2): [0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
    ("ga4", "wide", 0): [0.05, 0.2, 0.35, 0.1, 0.1, 0.1],
    ("ga4", "wide", 1): [0.1, 0.1, 0.1, 0.1, 0.1, 0.1],
    ("ga4", "wide", 2): [0.0, 0.0, 0.0, 0.0, 0.2, 0.31],
    ("ga1", "wide", 0): [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ("ga1", "wide", 1): [0.0, 0.1, 0.0, 0.0, 0.0, 0.0],
    ("ga1", "wide", 2): [0.0, 0.0, 0.0, 0.05, 0.05, 0.05],
    ("cmaes", "wide", 0): [0.2, 0.2, 0.2, 0.2, 0.2, 0.2],
    ("cmaes", "wide", 1): [0.0, 0.0, 0.0, 0.0, 0.4, 0.4],
    ("cmaes", "wide", 2): [0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
}
INF = math.inf
#: Runtimes by hand: 1 + the first index whose fitness reaches the target.
RUNTIMES = {
    ("ga4", "paper", 0): [2, 4, 5, INF, INF],
    ("ga4", "paper", 1): [1, 3, 5, 5, INF],
    ("ga4", "paper", 2): [4, 6, INF, INF, INF],
    ("cmaes", "paper", 0): [1, 3, 3, INF, INF],
    ("cmaes", "paper", 1): [6, 6, 6, 6, 6],
    ("cmaes", "paper", 2): [1, 1, INF, INF, INF],
    ("ga4", "wide", 0): [2, 3],
    ("ga4", "wide", 1): [1, INF],
    ("ga4", "wide", 2): [5, 6],
}
#: ERT on paper by hand (budget 6): (sum of runtimes, or 6 if unsolved) / successes.
ERT_PAPER = {
    "ga4": [(2 + 1 + 4) / 3, (4 + 3 + 6) / 3, (5 + 5 + 6) / 2, (6 + 5 + 6) / 1, INF],
    "cmaes": [(1 + 6 + 1) / 3, (3 + 6 + 1) / 3, (3 + 6 + 6) / 2, 18 / 1, 18 / 1],
    "ga1": [(6 + 3 + 6) / 2, INF, INF, INF, INF],
}


@pytest.fixture(scope="module")
def store(tmp_path_factory, tracked_run):
    """The 18 runs (3 optimisers x 2 problems x 3 seeds) in a fresh sqlite store."""
    from mlflow.tracking import MlflowClient

    folder = tmp_path_factory.mktemp("bench")
    uri = f"sqlite:///{folder / 'mlflow.db'}"
    for (optimizer, problem, seed), fitness in FITNESS.items():
        tracked_run(
            uri,
            "bench",
            folder / "runs",
            optimizer=optimizer,
            problem=problem,
            targets=TARGETS[problem],
            seed=seed,
            fitness=fitness,
            pop=POP,
            chromosome=[0.5, 0.25, 0.125 * seed],
        )
    return uri, MlflowClient(tracking_uri=uri)


@pytest.fixture(scope="module")
def data(store):
    from gaitbench.results.store import command_store

    uri, _ = store
    return collect(command_store(None, uri), "bench")


@pytest.fixture(scope="module")
def bench(data):
    return analyse(data)


def _finals(optimizer: str, problem: str) -> list[float]:
    return [max(FITNESS[(optimizer, problem, seed)]) for seed in range(3)]


# --- read back through the tracker ---------------------------------------------------------------


def test_the_contract_is_read_back(data):
    runs = {(r.optimizer, r.problem, int(r.seed)): r for r in map(problem_run, data.runs)}
    assert set(runs) == set(FITNESS)
    for key, run in runs.items():
        assert run.targets == tuple(TARGETS[key[1]])
        assert run.budget == run.spent == 6
        np.testing.assert_allclose(run.fitness, FITNESS[key])
        assert run.final_best == pytest.approx(max(FITNESS[key]))
    for key, expected in RUNTIMES.items():
        np.testing.assert_array_equal(runs[key].runtimes(), expected)


def test_ert_and_success_rate_by_hand(bench):
    for optimizer, erts in ERT_PAPER.items():
        rows = [t for t in bench.targets if t.problem == "paper" and t.optimizer == optimizer]
        assert [t.target for t in rows] == TARGETS["paper"]
        np.testing.assert_allclose([t.ert for t in rows], erts)
    ga4 = {t.target: t for t in bench.targets if t.problem == "paper" and t.optimizer == "ga4"}
    assert [ga4[t].successes for t in TARGETS["paper"]] == [3, 3, 2, 1, 0]
    assert ga4[0.6].rate == pytest.approx(2 / 3)
    # one run in three never reaches 0.6: (1/3)^3 = 3.7 % > 2.5 % of resamples have no success
    assert ga4[0.6].ert_high == INF and 5 <= ga4[0.6].ert_low <= 8
    assert ga4[0.95].ert_low == ga4[0.95].ert_high == INF


def test_runtime_ecdf_by_hand(bench):
    """ga4's 21 (problem, target, seed) triples: solved after 1,1 2,2 3,3 4,4 5,5,5,5 6,6."""
    pooled = bench.pooled_runtimes("ga4")
    assert pooled.size == 21
    grid = np.arange(1, 7)
    np.testing.assert_allclose(report_stats.ecdf(pooled, grid), np.array([2, 4, 6, 8, 12, 14]) / 21)
    area = sum(1 - math.log(r) / math.log(6) for r in [1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 5, 5, 6, 6])
    assert ecdf_area(pooled, 6) == pytest.approx(area / 21)


def test_paired_tests_equal_scipy(bench):
    """Seed 1 of wide ties ga1 and ga4 at 0.1: the zero difference counts half for each side,
    and the p-value is the sign-flip permutation one (scipy's exact table assumes no zeros)."""
    from scipy import stats

    for problem in TARGETS:
        pairs = [c for c in bench.comparisons if c.problem == problem]
        # rows in the order of the ranked mean over the report: cmaes, ga4, ga1
        assert [(c.a, c.b) for c in pairs] == [("cmaes", "ga4"), ("cmaes", "ga1"), ("ga4", "ga1")]
        for c in pairs:
            a, b = _finals(c.a, problem), _finals(c.b, problem)
            tie = any(np.subtract(a, b) == 0)
            method = stats.PermutationMethod() if tie else "exact"
            expected = stats.wilcoxon(a, b, zero_method="zsplit", method=method)
            assert (c.statistic, c.p) == pytest.approx((expected.statistic, expected.pvalue))
            assert c.n == 3
    # one family: Holm over every test of the report, Wilcoxon, fixed-target and post-hoc
    family = [*bench.comparisons, *bench.target_comparisons, *bench.posthoc_pairs]
    np.testing.assert_allclose([t.p_holm for t in family], report_stats.holm([t.p for t in family]))
    assert bench.family_sizes == {"all": int(np.isfinite([t.p for t in family]).sum())}
    ga4_ga1 = [c for c in bench.comparisons if c.problem == "paper"][2]
    assert ga4_ga1.rank_biserial == 1.0  # ga4 beats ga1 on every seed
    assert ga4_ga1.a12 == report_stats.vargha_delaney_a(
        _finals("ga4", "paper"), _finals("ga1", "paper")
    )


def test_friedman_equals_scipy_and_hand_ranks(bench):
    from scipy import stats

    result = bench.friedman
    names = ["cmaes", "ga4", "ga1"]
    assert result.names == names and result.blocks == 6
    columns = [_finals(n, "paper") + _finals(n, "wide") for n in names]
    expected = stats.friedmanchisquare(*columns)
    assert (result.statistic, result.p) == pytest.approx((expected.statistic, expected.pvalue))
    # ranks per block (1 = best), worked by hand from the final bests
    # (ga4: 1, 2, 2 on paper; 1, 2.5 tied with ga1, 1 on wide)
    assert result.mean_ranks == pytest.approx({"ga1": 17.5 / 6, "cmaes": 9 / 6, "ga4": 9.5 / 6})
    assert result.posthoc.shape == (3, 3)


def test_verdict_claims_only_what_its_family_supports(bench):
    """3 seeds: no test of the 44 in the family can reject, and the verdict says so, naming
    its family; it names no lowest-ERT winner, which no test backs."""
    text = bench.verdict
    assert text.startswith("**Family:** every pairwise comparison this report makes")
    assert "(6 Wilcoxon tests on the ranked value, 21 exact McNemar tests on success, " in text
    assert "44 tests, Holm-corrected together at α = 0.05" in text
    assert (
        "a difference is not detected for cmaes–ga4, cmaes–ga1 and ga4–ga1, and none can be: "
        "with 3 seeds the smallest attainable p is 0.25, not below α/m = 0.00114" in text
    )
    assert "lowest ERT" not in text and " > " not in text
    assert text.index("**paper**") < text.index("**wide**")
    assert text.count("Friedman over all 6 (problem, seed) blocks") == 1


def test_report_shows_the_benchmark_section(data, tmp_path):
    paths = write_report(data, tmp_path)
    markdown = paths["markdown"].read_text()
    assert markdown.index("## Benchmark: verdict") < markdown.index("## Table 3")
    ert = _table(markdown, "## Fixed target: ERT on paper")
    assert ert["ga4"][3].startswith("8.0 [") and ert["ga4"][5] == "∞ [∞, ∞]"
    ecdf_rows = _table(markdown, "## Runtime ECDF")
    assert ecdf_rows["ga4"][1:3] == ["21", "14/21"]
    # Table 3 is drawn for the paper problem alone: 3 repetitions, not 6
    table3 = _table(markdown, "## Table 3")
    assert {row[3] for row in table3.values()} == {"3"}
    for name in ("runtime_ecdf", "anytime_problems", "critical_difference"):
        assert paths[name].is_file() and f"figures/{name}.png" in markdown


def _table(markdown: str, heading: str) -> dict[str, list[str]]:
    lines = markdown.split(heading, 1)[1].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    rows = {}
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        cells = [cell.strip().strip("*") for cell in line.strip("|").split("|")]
        rows[cells[0]] = cells
    return rows


# --- pure functions ------------------------------------------------------------------------------


def test_runtime_counts_cached_duplicates_and_the_budget():
    assert list(runtimes([0.1, 0.5, 0.5, 0.9], [0.5, 0.9, 1.0])) == [2, 4, INF]
    assert list(runtimes([0.1, 0.5, 0.5, 0.9], [0.9], budget=3)) == [INF]
    assert ert([2, INF], [4, 10]) == 12.0


def test_ert_interval_without_failures_is_a_point():
    assert ert_interval([3, 3, 3], [6, 6, 6]) == (3.0, 3.0)


def test_rank_biserial_by_hand():
    """a − b = 1, −2, 3, 0: ranks of |d| 2, 3, 4 and 1; (2 + 4 − 3) / 10 with the zero split."""
    assert rank_biserial([1, 0, 3, 5], [0, 2, 0, 5]) == pytest.approx(0.3)


def test_vargha_delaney_equals_the_pairwise_count():
    """U / (n m) is, to the bit, the share of pairs A wins with ties counted half."""
    rng = np.random.default_rng(1)
    a, b = np.round(rng.normal(size=7), 1), np.round(rng.normal(size=5), 1)
    x, y = a[:, None], b[None, :]
    by_pairs = ((x > y).sum() + 0.5 * (x == y).sum()) / (a.size * b.size)
    assert report_stats.vargha_delaney_a(a, b) == by_pairs


def test_power_with_few_seeds():
    assert min_attainable_p(5) == 0.0625
    assert detectable_effect(5, 0.05) == INF  # 2/2^5 = 0.0625 is not below 0.05


def test_detectable_effect_is_where_simulated_power_crosses_80_percent():
    d = detectable_effect(10, 0.05, simulations=1000)
    assert 0.5 < d < 1.5
    assert wilcoxon_power(d, 10, 0.05, 1000) >= 0.8 > wilcoxon_power(d - 0.1, 10, 0.05, 1000)


def test_seeds_needed_is_the_are_corrected_paired_t():
    """Paired t, d_z = 1, α = 0.05, 80 %: n = 10 (power 0.803); / (3/π) = 10.47 -> 11."""
    assert seeds_needed(1.0, 0.05) == 11
    assert wilcoxon_power(1.0, 11, 0.05) >= 0.75
    assert seeds_needed(20.0, 0.05) == 6  # at least the n whose 2/2^n is below α
    assert seeds_needed(0.0, 0.05) == INF
    # far in the noncentral t's tail scipy returns NaN: the normal approximation takes over
    assert seeds_needed(-6.0209385215489535, 0.05 / 3) == 7 == seeds_needed(6.02, 0.05 / 3)


def test_paper_table3_column_needs_the_relative_reading():
    """The paper's own finals (one repetition each, curves shaped to them): "mean ≥ 0.6" gives
    GA-4 9 and GA-2 –; 0.6 x 0.832 = 0.499 gives the paper's GA-4 8, GA-2 10, GA-3 and GA-1 –."""
    curves = {
        "ga1": [0.1, 0.15, 0.2, 0.25, 0.3, 0.31, 0.32, 0.33, 0.34, 0.354],
        "ga2": [0.1, 0.2, 0.3, 0.35, 0.4, 0.42, 0.45, 0.47, 0.49, 0.501],
        "ga3": [0.1, 0.2, 0.3, 0.35, 0.4, 0.42, 0.45, 0.47, 0.48, 0.488],
        "ga4": [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.45, 0.52, 0.7, 0.832],
    }
    runs = [
        RunRecord(
            run_id=name,
            optimizer=name,
            seed="0",
            fitness="salehi2018_forward",
            sim="drake",
            pop_size="20",
            generations="10",
            commit="x",
            final={schema.FINAL_BEST: curve[-1]},
            curves={schema.BEST: np.array(curve)},
            anytime=(np.zeros(0), np.zeros(0)),
            evaluations=[],
            start_ms=0,
            end_ms=0,
        )
        for name, curve in curves.items()
    ]
    rows = {r.optimizer: r for r in protocol_tables.table3(ReportData("t", "", "0", None, runs))}
    assert {n: r.reaching for n, r in rows.items()} == {
        "ga1": None,
        "ga2": None,
        "ga3": None,
        "ga4": 9,
    }
    assert {n: r.reaching_share for n, r in rows.items()} == {
        n: paper for n, (_, paper) in PAPER_TABLE3.items()
    }
