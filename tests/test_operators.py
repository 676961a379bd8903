"""The genetic plugin's operators, GA compositions and baselines, driven as the core drives them.

Fast: analytic fitness only, no simulation.
"""

from __future__ import annotations

import pickle
import subprocess
import sys
from pathlib import Path

import gaitbench_plugins.genetic as genetic
import numpy as np
import pytest
from gaitbench_plugins.genetic import (
    BaselineConfig,
    GeneticConfig,
    check_optimizer_config,
)
from gaitbench_plugins.genetic.algorithms import run_ask_tell
from gaitbench_plugins.genetic.operators import (
    PlaneBlockCrossover,
    RandomPartsCrossover,
    RouletteWheelSelection,
    SingleGeneMutation,
    n_mutants,
    roulette_probabilities,
)
from omegaconf import OmegaConf
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.problems.single import Rastrigin, Sphere
from scipy.stats import chisquare

from gaitbench.genome import GeneLayout
from gaitbench.run import distinct_share

CONF = Path(__file__).resolve().parents[1] / "conf" / "optimizer"
GAS = ("ga1", "ga2", "ga3", "ga4")
BASELINES = ("ga", "de", "pso", "cmaes", "random")


def gene_layout(n_var: int = 87) -> GeneLayout:
    """Like the paper's chromosome: 15 polynomial genes, then A, B, C triples; varied bounds."""
    kinds = (["poly"] * 15 + ["A", "B", "C"] * n_var)[:n_var]
    planes = ["sagittal"] * (n_var // 2) + ["frontal"] * (n_var - n_var // 2)
    rng = np.random.default_rng(7)
    widths = {"poly": 0.2, "A": 0.2, "B": 5.0, "C": 0.6}
    lower = rng.uniform(-1.0, 1.0, n_var)
    upper = lower + np.array([widths[k] for k in kinds]) * rng.uniform(0.5, 1.5, n_var)
    names = tuple(
        f"{plane[0]}{i}_{kind}" for i, (plane, kind) in enumerate(zip(planes, kinds, strict=True))
    )
    return GeneLayout(names, tuple(planes), tuple(kinds), lower, upper)


LAYOUT = gene_layout()


def gait_problem(layout: GeneLayout = LAYOUT) -> Problem:
    """The core's GaitProblem: bounds only, evaluated outside pymoo."""
    return Problem(n_var=layout.size, n_obj=1, xl=layout.lower, xu=layout.upper)


def analytic_fitness(name: str, layout: GeneLayout = LAYOUT):
    """pymoo's Sphere or Rastrigin, its domain mapped onto the gene bounds; fitness = -F."""
    benchmark = {"sphere": Sphere, "rastrigin": Rastrigin}[name](n_var=layout.size)
    zl, zu = benchmark.bounds()

    def fitness(X: np.ndarray) -> np.ndarray:
        Z = zl + (X - layout.lower) / (layout.upper - layout.lower) * (zu - zl)
        return -benchmark.evaluate(Z)[:, 0]

    return fitness


def uniform_population(seed: int, n: int = 20, layout: GeneLayout = LAYOUT) -> np.ndarray:
    return np.random.default_rng(seed).uniform(layout.lower, layout.upper, (n, layout.size))


def optimizer_config(name: str, **overrides):
    """The shipped YAML merged onto its schema, as Hydra composes ``optimizer=<name>``."""
    raw = OmegaConf.load(CONF / f"{name}.yaml")
    schema = raw.pop("defaults")[0]
    node = GeneticConfig if schema == "genetic_schema" else BaselineConfig
    cfg = OmegaConf.merge(OmegaConf.structured(node), raw)
    for key, value in overrides.items():
        OmegaConf.update(cfg, key, value)
    return cfg


def build(name: str, initial: np.ndarray, seed: int, **overrides):
    cfg = optimizer_config(name, **overrides)
    factory = genetic.make_genetic if cfg.plugin == "genetic" else genetic.make_baseline
    return factory(cfg, LAYOUT, initial, seed)


def population(F: np.ndarray) -> Population:
    pop = Population.new(X=np.zeros((len(F), 3)))
    pop.set("F", np.asarray(F, dtype=float)[:, None])
    return pop


class TestRouletteWheelSelection:
    @pytest.mark.parametrize(
        ("fitness", "expected"),
        [
            ([1.0, 2.0, 3.0, 4.0], [0.1, 0.2, 0.3, 0.4]),
            ([0.0, 0.0, 0.0, 0.0], [0.25, 0.25, 0.25, 0.25]),
            ([-3.0, -1.0, 0.0, 1.0], [0.0, 2 / 9, 3 / 9, 4 / 9]),
            ([-2.0, -2.0, -2.0, -2.0], [0.25, 0.25, 0.25, 0.25]),
            ([0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.25, 0.75]),
            ([np.nan, 1.0, 1.0, -np.inf], [0.0, 0.5, 0.5, 0.0]),
        ],
    )
    def test_probabilities_follow_the_documented_shift(self, fitness, expected):
        """Proportionate; negative fitness shifted so the worst weighs 0; all-zero is uniform."""
        F = -np.array(fitness)
        np.testing.assert_allclose(roulette_probabilities(F), expected)

    @pytest.mark.parametrize(
        "fitness", [[1.0, 2.0, 3.0, 4.0], [0.0, 0.0, 0.0, 0.0], [-3.0, -1.0, 0.5, 1.0]]
    )
    def test_frequencies_match_the_probabilities(self, fitness):
        """Drawn parents follow the wheel (chi-square, fixed seed), incl. zero and negative."""
        pop = population(-np.array(fitness))
        draws = RouletteWheelSelection().do(
            None, pop, 5000, 2, to_pop=False, random_state=np.random.default_rng(0)
        )
        assert draws.shape == (5000, 2)
        p = roulette_probabilities(pop.get("F"))
        support = p > 0
        counts = np.bincount(draws.ravel(), minlength=len(p))
        assert counts[~support].sum() == 0
        result = chisquare(counts[support], counts.sum() * p[support])
        assert result.pvalue > 0.01


def parents(n_matings: int = 50, layout: GeneLayout = LAYOUT) -> np.ndarray:
    """Two parent arrays with all-distinct genes, shaped as pymoo gives them to Crossover._do."""
    rng = np.random.default_rng(3)
    return rng.uniform(layout.lower, layout.upper, (2, n_matings, layout.size))


class TestRandomPartsCrossover:
    def test_children_hold_parental_genes_and_complement_each_other(self):
        """At every locus one child has parent 1's gene and its sibling parent 2's."""
        X = parents()
        Y = RandomPartsCrossover()._do(None, X, random_state=np.random.default_rng(0))
        assert Y.shape == X.shape
        from_first = Y[0] == X[0]
        assert np.all(from_first | (Y[0] == X[1]))
        np.testing.assert_array_equal(Y[1], np.where(from_first, X[1], X[0]))

    def test_swaps_each_gene_with_the_given_probability(self):
        """Swapped loci are scattered, about ``swap_prob`` of them."""
        X = parents(400)
        Y = RandomPartsCrossover(swap_prob=0.3)._do(None, X, random_state=np.random.default_rng(1))
        swapped = Y[0] != X[0]
        assert abs(swapped.mean() - 0.3) < 0.01
        assert 0 < swapped[0].sum() < LAYOUT.size


class TestPlaneBlockCrossover:
    def test_each_plane_comes_whole_from_one_parent(self):
        """A child's sagittal genes all come from one parent, its frontal genes all from one."""
        X = parents()
        sagittal = LAYOUT.plane_mask("sagittal")
        Y = PlaneBlockCrossover(sagittal)._do(None, X, random_state=np.random.default_rng(0))
        for child, sibling in ((0, 1), (1, 0)):
            for mask in (sagittal, ~sagittal):
                from_first = np.all(Y[child][:, mask] == X[0][:, mask], axis=1)
                from_second = np.all(Y[child][:, mask] == X[1][:, mask], axis=1)
                assert np.all(from_first ^ from_second)
            # The two planes of a child come from different parents: a real swap.
            assert not np.any(np.all(Y[child] == X[0], axis=1) | np.all(Y[child] == X[1], axis=1))
            np.testing.assert_array_equal(Y[child] + Y[sibling], X[0] + X[1])


class TestSingleGeneMutation:
    @pytest.mark.parametrize(("n", "expected"), [(20, 2), (5, 1), (4, 0), (15, 2), (25, 3)])
    def test_rounds_half_up(self, n, expected):
        """10 % of n children, rounded half up."""
        assert n_mutants(n, 0.1) == expected

    @pytest.mark.parametrize("draw", ["uniform", "gaussian"])
    @pytest.mark.parametrize("n", [20, 25, 5])
    def test_changes_exactly_one_gene_of_exactly_the_rounded_share(self, draw, n):
        """round(10 % × n) children change, each in exactly one gene, within its bounds."""
        scale = {"poly": 0.1, "A": 0.1, "B": 0.1, "C": 0.1}
        mutation = SingleGeneMutation(LAYOUT.kinds, rate=0.1, draw=draw, scale=scale)
        X = uniform_population(0, n)
        for seed in range(20):
            Y = mutation._do(gait_problem(), X, random_state=np.random.default_rng(seed))
            changed = Y != X
            assert changed.any(axis=1).sum() == n_mutants(n, 0.1)
            assert set(changed.sum(axis=1)) <= {0, 1}
            assert np.all((Y >= LAYOUT.lower) & (Y <= LAYOUT.upper))

    def test_gaussian_steps_follow_the_scale_per_kind(self):
        """A gaussian draw moves a gene by about scale[kind] × its bound width."""
        mutation = SingleGeneMutation(
            LAYOUT.kinds, draw="gaussian", scale={"poly": 0.01, "A": 0.01, "B": 0.01, "C": 0.5}
        )
        X = np.tile((LAYOUT.lower + LAYOUT.upper) / 2, (4000, 1))
        Y = X.copy()
        mutation.redraw(gait_problem(), Y, np.arange(len(Y)), np.random.default_rng(0))
        rows, genes = np.nonzero(Y != X)
        steps = np.abs(Y - X)[rows, genes] / (LAYOUT.upper - LAYOUT.lower)[genes]
        is_c = np.array(LAYOUT.kinds)[genes] == "C"
        assert np.median(steps[~is_c]) < 0.01 < np.median(steps[is_c])


def fixed_gene_layout() -> GeneLayout:
    """A layout whose bounds leave only one gene free."""
    lower, upper = LAYOUT.lower.copy(), LAYOUT.lower.copy()
    upper[10] += 1.0
    return GeneLayout(LAYOUT.names, LAYOUT.planes, LAYOUT.kinds, lower, upper)


def test_mutation_never_picks_a_gene_with_equal_bounds():
    """Only genes that can change are chosen."""
    layout = fixed_gene_layout()
    mutation = SingleGeneMutation(layout.kinds)
    X = np.tile(layout.lower, (20, 1))
    Y = mutation._do(gait_problem(layout), X, random_state=np.random.default_rng(0))
    assert set(np.nonzero(Y != X)[1]) == {10}


class TestSurvival:
    def test_generational_children_replace_parents(self):
        """After a tell, GA-1..GA-3's population is exactly the children just told."""
        fitness = analytic_fitness("sphere")
        for name in ("ga1", "ga2", "ga3"):
            algorithm = build(name, uniform_population(1), seed=0)
            algorithm.setup(gait_problem(), seed=0)
            for _ in range(3):
                pop = algorithm.ask()
                pop.set("F", -fitness(pop.get("X"))[:, None])
                algorithm.tell(infills=pop)
                np.testing.assert_array_equal(algorithm.pop.get("X"), pop.get("X"))

    def test_ga4_never_loses_its_best_and_generational_gas_can(self):
        """GA-4's population best never drops; each of GA-1..GA-3 drops it at least once."""
        fitness = analytic_fitness("sphere")
        for name in GAS:
            trace = run_ask_tell(
                build(name, uniform_population(2), seed=0), gait_problem(), fitness, 400, seed=0
            )
            best = np.array([f.max() for f in trace.population_fitness])
            drops = np.diff(best) < 0
            assert drops.any() == (name != "ga4"), name


class TestDuplicates:
    def test_distinct_share_counts_clones_once(self):
        """Four rows of which two are clones: three distinct genomes."""
        X = np.array([[1.0, 2.0], [1.0, 2.0], [0.0, 2.0], [1.0, 3.0]])
        assert distinct_share(X) == 0.75
        assert distinct_share(X[:1]) == 1.0
        with pytest.raises(ValueError, match="non-empty"):
            distinct_share(np.empty((0, 2)))

    @staticmethod
    def _clones(mode: str) -> tuple[list[float], list[bool]]:
        """Per generation: share of distinct asked genomes, and whether any repeats a member."""
        fitness = analytic_fitness("sphere")
        algorithm = build("ga4", uniform_population(3), seed=0, eliminate_duplicates=mode)
        algorithm.setup(gait_problem(), seed=0)
        shares, repeats = [], []
        for _ in range(30):
            current = algorithm.pop
            members = set() if current is None else {x.tobytes() for x in current.get("X")}
            pop = algorithm.ask()
            X = pop.get("X")
            shares.append(distinct_share(X))
            repeats.append(bool(members & {x.tobytes() for x in X}))
            pop.set("F", -fitness(X)[:, None])
            algorithm.tell(infills=pop)
        return shares, repeats

    def test_elitist_ga_fills_with_clones_by_default(self):
        """Paper-literal GA-4 (eliminate_duplicates=none) asks for clones of its members."""
        shares, repeats = self._clones("none")
        assert min(shares) < 0.5 and any(repeats)

    @pytest.mark.parametrize("mode", ["mutate", "pymoo"])
    def test_elimination_asks_only_new_genomes(self, mode):
        """With elimination on, no child equals a sibling or a current population member."""
        shares, repeats = self._clones(mode)
        assert min(shares) == 1.0
        assert not any(repeats)


class TestConfig:
    @pytest.mark.parametrize(
        ("key", "value", "message"),
        [
            ("pop_size", 0, "pop_size=0.*integer >= 2"),
            ("generations", -1, "generations=-1.*integer >= 1"),
            ("mutation.rate", 1.5, r"mutation.rate=1.5.*\[0, 1\]"),
            ("selection", "tournament", "selection='tournament'.*random, roulette"),
            ("crossover.name", "sbx", "crossover.name='sbx'.*random_parts, plane_block"),
            ("survival", "steady", "survival.*generational, elitist"),
            ("mutation.draw", "cauchy", "mutation.draw.*uniform, gaussian"),
            ("mutation.scale.B", -0.1, "mutation.scale.B"),
            ("eliminate_duplicates", "yes", "eliminate_duplicates.*none, pymoo, mutate"),
        ],
    )
    def test_rejects_out_of_range_values_naming_the_key(self, key, value, message):
        """A bad value raises ValueError naming the key and what is allowed."""
        with pytest.raises(ValueError, match=message):
            check_optimizer_config(optimizer_config("ga4", **{key: value}))

    def test_rejects_bad_baseline_values(self):
        """Baselines share the budget checks, and the plugin name is checked."""
        with pytest.raises(ValueError, match="pop_size=1"):
            check_optimizer_config(optimizer_config("de", pop_size=1))
        with pytest.raises(ValueError, match="plugin='pymoo_nsga2'.*random_search"):
            check_optimizer_config(BaselineConfig(plugin="pymoo_nsga2"))

    @pytest.mark.parametrize("name", GAS + BASELINES)
    def test_shipped_options_are_valid(self, name):
        """Every shipped YAML passes the checks and names a registered plugin."""
        cfg = optimizer_config(name)
        check_optimizer_config(cfg)
        # The budget is the problem's (budget.evaluations); generations is only a shorthand.
        assert cfg.name == name and cfg.pop_size == 20 and cfg.generations is None

    def test_check_config_hook_checks_only_its_own_optimisers(self):
        """The hook validates cfg.optimizer for this plugin's optimisers and ignores others."""
        bad = OmegaConf.create({"optimizer": OmegaConf.to_container(optimizer_config("ga1"))})
        bad.optimizer.mutation.rate = 2.0
        with pytest.raises(ValueError, match="mutation.rate"):
            genetic.gaitbench_check_config(bad)
        genetic.gaitbench_check_config(OmegaConf.create({"optimizer": {"plugin": "other"}}))

    def test_hydra_composes_every_option_onto_its_schema(self):
        """``optimizer=<name>`` composes through Hydra with the schemas this plugin registers."""
        from hydra import compose, initialize_config_module
        from hydra.core.config_store import ConfigStore
        from hydra.core.global_hydra import GlobalHydra

        store = ConfigStore.instance()
        genetic.gaitbench_register_configs(
            lambda group, name, node: store.store(group=group, name=name, node=node)
        )
        GlobalHydra.instance().clear()
        try:
            with initialize_config_module(config_module="gaitbench_conf", version_base="1.3"):
                for name in GAS + BASELINES:
                    cfg = compose(f"optimizer/{name}", overrides=["optimizer.pop_size=30"])
                    assert cfg.optimizer.name == name and cfg.optimizer.pop_size == 30
                with pytest.raises(Exception, match="pop_size"):
                    compose("optimizer/ga4", overrides=["optimizer.pop_size=abc"])
        finally:
            GlobalHydra.instance().clear()

    def test_plugin_module_does_not_import_pymoo(self):
        """Loading the plugin (as the plugin manager does for every command) stays light."""
        code = "import sys, gaitbench_plugins.genetic; print('pymoo' in sys.modules)"
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        assert out.stdout.strip() == "False", out.stderr

    def test_registers_every_optimizer_and_both_schemas(self):
        """The hooks register the GA plugin, each baseline and the two schemas."""
        optimizers, configs = {}, {}
        genetic.gaitbench_register_optimizers(lambda name, obj: optimizers.setdefault(name, obj))
        genetic.gaitbench_register_configs(lambda g, n, node: configs.setdefault((g, n), node))
        assert set(optimizers) == {"genetic", *genetic.BASELINES}
        assert configs == {
            ("optimizer", "genetic_schema"): GeneticConfig,
            ("optimizer", "baseline_schema"): BaselineConfig,
        }

    def test_rejects_an_initial_population_that_does_not_fit(self):
        """Wrong gene count, wrong row count or out-of-bounds genes are errors, not clipping."""
        with pytest.raises(ValueError, match="needs"):
            build("ga4", uniform_population(0)[:, :10], seed=0)
        with pytest.raises(ValueError, match="pop_size is 20"):
            build("pso", uniform_population(0, n=19), seed=0)
        outside = uniform_population(0)
        outside[3, 5] = LAYOUT.upper[5] + 1.0
        with pytest.raises(ValueError, match=LAYOUT.names[5]):
            build("ga1", outside, seed=0)


ALL = GAS + BASELINES


class TestAskTell:
    @pytest.mark.parametrize("name", ALL)
    def test_first_ask_is_the_initial_population(self, name):
        """Every optimiser starts from the shared initial population (common random numbers)."""
        initial = uniform_population(4)
        algorithm = build(name, initial, seed=0)
        algorithm.setup(gait_problem(), seed=0, verbose=False)
        np.testing.assert_array_equal(algorithm.ask().get("X"), initial)

    @pytest.mark.parametrize("name", ALL)
    def test_same_seed_same_run_different_seed_different_run(self, name):
        """Same seed and population: identical asks; another seed: different offspring."""
        initial, fitness = uniform_population(5), analytic_fitness("rastrigin")

        def asked(seed: int) -> np.ndarray:
            algorithm = build(name, initial, seed=seed)
            return np.vstack(run_ask_tell(algorithm, gait_problem(), fitness, 100, seed).asked)

        first = asked(0)
        assert first.shape == (100, LAYOUT.size)
        np.testing.assert_array_equal(first, asked(0))
        assert not np.array_equal(first[20:], asked(1)[20:])

    @pytest.mark.parametrize("name", ALL)
    def test_runs_on_after_a_checkpoint_round_trip(self, name):
        """Pickled after a generation, an optimiser continues as if never interrupted."""
        if name == "cmaes":
            pytest.skip("pymoo's CMAES drops its cma generator when pickled (not resumable)")
        fitness = analytic_fitness("sphere")

        def tell(algorithm) -> np.ndarray:
            pop = algorithm.ask()
            pop.set("F", -fitness(pop.get("X"))[:, None])
            algorithm.tell(infills=pop)
            return pop.get("X")

        algorithm = build(name, uniform_population(6), seed=3)
        algorithm.setup(gait_problem(), seed=3, verbose=False)
        tell(algorithm)
        tell(algorithm)
        copy = pickle.loads(pickle.dumps(algorithm))
        for _ in range(2):
            np.testing.assert_array_equal(tell(algorithm), tell(copy))

    @pytest.mark.parametrize("benchmark", ["sphere", "rastrigin"])
    @pytest.mark.parametrize("name", ALL)
    def test_improves_on_its_initial_population_within_the_budget(self, name, benchmark):
        """20 × 10 evaluations beat the initial population's best in >= 8 of 10 repetitions
        (GA-1: >= 5).

        Not in every one: random search and GA-1 have no selection pressure, so their best of
        200 is the initial best of 20 with probability ~ 20/200 (GA-3 also missed once here).
        GA-1's independent pairs add drift: parents never drawn lose their genes, so its pool
        narrows without being steered, and it beat its start in 6-7 of 10 here.
        """
        fitness, improved = analytic_fitness(benchmark), 0
        for repetition in range(10):
            initial = uniform_population(100 + repetition)
            algorithm = build(name, initial, seed=repetition)
            trace = run_ask_tell(algorithm, gait_problem(), fitness, 200, seed=repetition)
            assert sum(len(X) for X in trace.asked) == 200
            assert all(np.all((X >= LAYOUT.lower) & (X <= LAYOUT.upper)) for X in trace.asked)
            improved += trace.best > fitness(initial).max()
        assert improved >= (5 if name == "ga1" else 8)
