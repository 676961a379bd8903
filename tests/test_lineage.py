"""Lineage: what the operators did, checked from each run's lineage.parquet alone.

Short real runs (Drake, 1-s episodes, 6 chromosomes) through the core and the MLflow tracker;
the file is read back from the run's MLflow artifacts. Then recording against no recording,
and an interrupted run resumed against an uninterrupted one.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from gaitbench_plugins.genetic.algorithms import run_ask_tell
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf
from pymoo.core.mating import Mating

from gaitbench import lineage, plugins
from gaitbench.analysis import lineage as analysis
from gaitbench.config import compose
from gaitbench.results.store import command_store
from gaitbench.run import GaitProblem, run
from gaitbench.testing import InterruptAfter

POP = 6


def config(folder: Path, optimizer: str, *overrides: str, evaluations: int = 48, name: str = ""):
    return compose(
        [
            f"optimizer={optimizer}",
            "sim=drake",
            f"optimizer.pop_size={POP}",
            f"budget.evaluations={evaluations}",
            "sim.max_seconds=1.0",
            "evaluator=serial",
            "finish.replay=false",
            f"tracker.tracking_uri=sqlite:///{folder}/mlflow.db",
            f"output_dir={folder}/{name or optimizer}",
            *overrides,
        ]
    )


def from_mlflow(folder: Path, result) -> lineage.LineageTable:
    """The lineage artifact of the run just made, as the report downloads it."""
    client = MlflowClient(f"sqlite:///{folder}/mlflow.db")
    (found,) = client.search_runs(
        [client.get_experiment_by_name("gaitbench").experiment_id],
        f"tags.`gaitbench.output_dir` = '{result.output_dir}'",
    )
    store = command_store("mlflow", f"sqlite:///{folder}/mlflow.db")
    with tempfile.TemporaryDirectory() as out:
        path = store.fetch(found.info.run_id, lineage.FILE, Path(out))
        assert path is not None, "lineage.parquet was not logged"
        return lineage.read(path)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Real short runs of GA-1, GA-1 read as a permutation, GA-3 and GA-4."""
    folder = tmp_path_factory.mktemp("lineage")
    made = {}
    for name, optimizer, overrides in (
        ("ga1", "ga1", ()),
        ("ga1-permutation", "ga1", ("optimizer.selection=random",)),
        ("ga3", "ga3", ()),
        ("ga4", "ga4", ()),
    ):
        result = run(config(folder, optimizer, *overrides, name=name))
        made[name] = (result, from_mlflow(folder, result))
    return made


def bred(table: lineage.LineageTable) -> np.ndarray:
    return np.flatnonzero(table["origin"] == "offspring")


def crossover_child(table: lineage.LineageTable, row: int) -> np.ndarray:
    """The child's genes before mutation, rebuilt from its parents' rows and its donors."""
    parents = [int(table["parent_1"][row]), int(table["parent_2"][row])]
    donors = np.array([int(d) - 1 for d in table["donors"][row]])
    genes = table.genes
    return np.where(donors == 0, genes[parents[0]], genes[parents[1]])


def test_every_evaluation_has_a_row_with_its_genes_and_figures(runs):
    """One row per evaluation, ids in order, genes under their names, figures as evaluated."""
    result, table = runs["ga4"]
    assert len(table) == result.evaluations_requested == 48
    assert list(table["chromosome_id"]) == list(range(48))
    assert list(table["fitness"]) == [e.fitness for e in result.evaluations]
    assert list(table["generation"]) == [e.generation for e in result.evaluations]
    best = int(np.argmax(table["fitness"]))
    assert table.genes[best].tobytes() == result.best_chromosome.tobytes()
    assert set(table["origin"][:POP]) == {"initial"}
    assert set(table["origin"][POP:]) == {"offspring"}


def test_csv_view_has_the_same_rows(runs):
    import csv

    result, table = runs["ga4"]
    with open(result.output_dir / lineage.CSV_FILE, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(table)
    name = table.layout.names[7]
    assert [float(r[name]) for r in rows] == list(table[name])
    assert [r["operator"] for r in rows] == list(table["operator"])


def test_ga3_children_take_the_sagittal_block_from_one_parent_the_rest_from_the_other(runs):
    _, table = runs["ga3"]
    sagittal = table.layout.plane_mask("sagittal")
    rows = bred(table)
    assert len(rows) == 48 - POP
    for row in rows:
        donors = np.array([int(d) for d in table["donors"][row]])
        if table["crossover"][row] == "none":
            continue
        assert table["crossover"][row] == "plane_block"
        assert len(set(donors[sagittal])) == 1 and len(set(donors[~sagittal])) == 1
        assert donors[sagittal][0] != donors[~sagittal][0]
        # The genes are the donors' (mutation aside): the block really moved.
        changed = crossover_child(table, row) != table.genes[row]
        assert changed.sum() <= 1
    swapped = [r for r in rows if table["parent_1"][r] != table["parent_2"][r]]
    assert swapped, "some GA-3 matings must pair two different parents"


def test_a_mutated_child_differs_from_its_crossover_child_in_exactly_the_named_gene(runs):
    checked = 0
    for name in ("ga1", "ga3", "ga4"):
        _, table = runs[name]
        for row in bred(table):
            changed = np.flatnonzero(crossover_child(table, row) != table.genes[row])
            named = table["mutated_genes"][row]
            if table["operator"][row] == "mutated":
                assert [table.layout.names[i] for i in changed] == [named], (name, row)
                checked += 1
            else:
                assert changed.size == 0 and named is None, (name, row)
    # 10 % of 6 children rounds to 1 mutant per generation: 7 generations x 3 GAs.
    assert checked == 21


def test_ga4_population_best_never_drops(runs):
    """The population after each generation, rebuilt from generation and alive_until."""
    _, table = runs["ga4"]
    best = []
    for generation in range(1, int(table["generation"].max()) + 1):
        members = analysis.population(table, generation)
        assert members.sum() == POP
        best.append(table["fitness"][members].max())
    assert np.all(np.diff(best) >= 0)
    assert best[-1] == table["fitness"].max()


def _matings_per_parent(table: lineage.LineageTable) -> list[np.ndarray]:
    """Per generation after the first: how many matings each parent id joined."""
    counts = []
    for generation in range(2, int(table["generation"].max()) + 1):
        rows = bred(table)[table["generation"][bred(table)] == generation]
        pairs = {
            int(table["mating"][r]): (table["parent_1"][r], table["parent_2"][r]) for r in rows
        }
        ids = np.array(list(pairs.values()), dtype=int).ravel()
        counts.append(np.unique(ids, return_counts=True)[1])
    return counts


def test_ga1_pairs_two_different_parents_and_draws_pairs_independently(runs):
    """``selection: random_pairs``: never one individual twice in a pair; pairs drawn with
    replacement, so some individual mates twice in a generation. pymoo's permutation
    (``selection: random``) makes every individual a parent exactly once."""
    _, table = runs["ga1"]
    rows = bred(table)
    assert set(table["selection"][rows]) == {"random_pairs"}
    assert np.all(table["parent_1"][rows] != table["parent_2"][rows])
    for mating in set(table["mating"][rows]):
        siblings = rows[table["mating"][rows] == mating]
        assert len(siblings) == 2
        a, b = (table["donors"][r] for r in siblings)
        assert all(x != y for x, y in zip(a, b, strict=True)), "siblings are complements"
    assert any(c.max() >= 2 for c in _matings_per_parent(table))
    _, permutation = runs["ga1-permutation"]
    assert all(list(c) == [1] * POP for c in _matings_per_parent(permutation))


def test_cache_duplicates_point_to_identical_genes(runs):
    """Every cached evaluation names the first evaluation of the same genes, and only those."""
    found = 0
    for _, table in runs.values():
        duplicate = np.isfinite(table["duplicate_of"])
        np.testing.assert_array_equal(duplicate, table["cached"])
        for row in np.flatnonzero(duplicate):
            first = int(table["duplicate_of"][row])
            assert first < row and not table["cached"][first]
            assert table.genes[first].tobytes() == table.genes[row].tobytes()
            assert table["fitness"][first] == table["fitness"][row]
        found += duplicate.sum()
    assert found > 0, "GA-4 clones its best: some evaluations come from the cache"


def test_recording_changes_no_asked_chromosome(runs):
    """GA-4 driven again without recording (pymoo's own Mating of the same operators, which
    passes no record; no ids on the individuals) asks the same chromosomes, generation by
    generation, and is told the same fitness values (looked up in the recorded run)."""
    result, table = runs["ga4"]
    fitness_of = {x.tobytes(): f for x, f in zip(table.genes, table["fitness"], strict=True)}
    cfg = OmegaConf.load(result.output_dir / "config.yaml")
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    initial = gait.initial_population(POP, np.random.default_rng(cfg.seed))
    algorithm = plugins.get("optimizer", "genetic")(cfg.optimizer, gait.layout, initial, cfg.seed)
    paper = algorithm.mating
    algorithm.mating = Mating(paper.selection, paper.crossover, paper.mutation)
    trace = run_ask_tell(
        algorithm,
        GaitProblem(gait.layout),
        lambda X: np.array([fitness_of[x.tobytes()] for x in X]),
        budget=48,
        seed=cfg.seed,
    )
    np.testing.assert_array_equal(np.vstack(trace.asked), table.genes)
    assert list(np.concatenate(trace.fitness)) == list(table["fitness"])


@pytest.mark.parametrize("optimizer", ["ga4", "de"])
def test_resumed_run_writes_the_lineage_of_an_uninterrupted_one(tmp_path, optimizer):
    whole = run(config(tmp_path, optimizer, evaluations=30))
    cut = config(tmp_path / "cut", optimizer, evaluations=30)
    with pytest.raises(KeyboardInterrupt):
        run(cut, extra_plugins=[InterruptAfter(2)])
    assert len(pq.read_table(Path(cut.output_dir) / lineage.FILE)) == 2 * POP
    resumed = run(compose([f"resume={cut.output_dir}"]))
    assert resumed.best_chromosome.tobytes() == whole.best_chromosome.tobytes()
    a, b = (pq.read_table(r.output_dir / lineage.FILE) for r in (whole, resumed))
    timing = ["wall_seconds"]  # an episode's wall time differs between any two runs
    assert a.drop(timing).equals(b.drop(timing))
    assert a.schema.metadata == b.schema.metadata


@pytest.mark.parametrize(
    ("optimizer", "origin"),
    [("de", "de_trial"), ("random", "sampled"), ("resample", "sampled"), ("pso", "unknown")],
)
def test_baselines_record_what_they_can(tmp_path, optimizer, origin):
    """No parents for sampled genomes; a DE trial names its target, a member of the
    population it was made from; an optimiser that labels nothing is ``unknown``."""
    result = run(config(tmp_path, optimizer, evaluations=24))
    table = lineage.read(result.output_dir / lineage.FILE)
    later = table["generation"] > 1
    assert set(table["origin"][~later]) == {"initial"}
    assert set(table["origin"][later]) == {origin}
    targets = table["parent_1"][later]
    if origin == "de_trial":
        for row, target in zip(np.flatnonzero(later), targets.astype(int), strict=True):
            generation = table["generation"][row]
            assert table["generation"][target] < generation <= table["alive_until"][target] + 1
    else:
        assert np.isnan(targets.astype(float)).all()


def test_analysis_on_a_hand_made_table():
    """Credit, improvements, diversity and drift on four rows worked by hand."""
    from gaitbench.genome import GeneLayout

    layout = GeneLayout(
        ("a", "b"), ("sagittal", "frontal"), ("poly", "A"), np.zeros(2), np.array([1.0, 2.0])
    )
    columns = {
        "chromosome_id": np.arange(4),
        "generation": np.array([1, 1, 2, 2]),
        "operator": np.array(["initial", "initial", "crossover", "mutated"]),
        "parent_1": np.array([np.nan, np.nan, 0, 0]),
        "parent_2": np.array([np.nan, np.nan, 1, 0]),
        "alive_until": np.array([1, 1, 2, 2]),
        "fitness": np.array([0.2, 0.5, 0.4, 0.9]),
        "a": np.array([0.0, 1.0, 0.0, 1.0]),
        "b": np.array([0.0, 2.0, 2.0, 2.0]),
    }
    table = lineage.LineageTable(columns, layout)
    np.testing.assert_array_equal(analysis.improvements(table), [False, False, False, True])
    credit = analysis.operator_credit(table)
    assert credit["crossover"].better_than_parents == 0.0  # 0.4 < max(0.2, 0.5)
    assert credit["mutated"].better_than_parents == 1.0 and credit["mutated"].improvements == 1
    distance, distinct = analysis.diversity(table)
    # Generation 1: (0, 0) and (1, 1) in bound widths: distance √2 / √2 = 1.
    # Generation 2: (0, 1) and (1, 1): distance 1 / √2.
    np.testing.assert_allclose(distance, [1.0, 1 / np.sqrt(2)])
    np.testing.assert_array_equal(distinct, [1.0, 1.0])
    best, reference = analysis.drift(table)
    # Best = row 3, (1, 1); generation-1 mean (0.5, 0.5).
    assert best == {"poly": 0.5, "A": 0.5, "sagittal": 0.5, "frontal": 0.5}
    assert reference == {"poly": 0.5, "A": 0.5, "sagittal": 0.5, "frontal": 0.5}
    # Best (1, 1): both genes on the upper bound; generation 1: rows (0, 0), (1, 1), all on one.
    assert analysis.at_bounds(table) == (1.0, 1.0)
    table.columns["a"] = np.array([0.5, 0.5, 0.0, 0.995])
    # Best (0.995, 1): within 1 % of the bound width; generation 1: half of its genes.
    assert analysis.at_bounds(table) == (1.0, 0.5)


def test_lineage_sections_in_the_report(runs, tmp_path):
    """The report of the runs above has the three sections with numbers from their files."""
    from gaitbench.analysis.data import collect
    from gaitbench.analysis.writer import write_report

    folder = Path(runs["ga4"][0].output_dir).parent
    data = collect(command_store("mlflow", f"sqlite:///{folder}/mlflow.db"), "gaitbench")
    with tempfile.TemporaryDirectory() as out:
        paths = write_report(data, Path(out))
        markdown = paths["markdown"].read_text()
        assert paths["diversity"].stat().st_size > 10_000
    for heading in (
        "Diversity per generation",
        "Operator credit",
        "Gene drift of the best",
        "Best gaits at the box's bounds",
    ):
        assert f"## {heading}" in markdown
    assert markdown.index("## Diversity") < markdown.index("## Fig. 6")
    section = analysis.analyse(data)
    ga3 = [r for r in section.credit if r.optimizer == "ga3"]
    assert {r.operator for r in ga3} <= {"crossover", "mutated", "clone"}
    assert sum(r.children for r in ga3) == 48 - POP
    assert "generation 1 member (reference)" in section.drift
