"""The run loop in-process, on a stub simulator plugin (no engine): evaluation budgets,
fixed-target stops, the null baseline and GA-1's pairing."""

import numpy as np
import pytest
from omegaconf import OmegaConf

from gaitbench import plugins, testing
from gaitbench.config import compose
from gaitbench.results import schema
from gaitbench.run import ConfigError, check_config, evaluation_budget, run


def stub_config(folder, optimizer: str = "ga4", problem: str = "uniform"):
    """The default config on gaitbench.testing's stub simulator and fitness, one process."""
    return testing.stub_config(folder, [f"optimizer={optimizer}", f"problem={problem}"])


def set_(cfg, **values):
    for key, value in values.items():
        OmegaConf.update(cfg, key.replace("__", "."), value, force_add=True)
    return cfg


@pytest.mark.parametrize("optimizer", ["ga1", "ga2", "ga3", "ga4", "resample", "random", "de"])
def test_budget_is_exact_when_the_population_does_not_divide_it(tmp_path, optimizer):
    cfg = stub_config(tmp_path, optimizer)
    set_(cfg, optimizer__pop_size=6, budget__evaluations=20)
    result = run(cfg)
    assert result.evaluations_requested == 20
    assert len(result.evaluations) == 20
    assert [g.evaluations_requested for g in result.generations] == [6, 12, 18, 20]


def test_generations_is_shorthand_for_the_budget(tmp_path):
    cfg = set_(stub_config(tmp_path), optimizer__pop_size=5, optimizer__generations=3)
    assert evaluation_budget(cfg) == 15
    assert run(cfg).evaluations_requested == 15


def test_target_stops_the_run_after_the_generation_that_reaches_it(tmp_path):
    whole = run(set_(stub_config(tmp_path), optimizer__pop_size=10, budget__evaluations=200))
    target = whole.generations[2].best_fitness
    assert target > whole.generations[1].best_fitness, "the stub landscape must improve"
    cfg = set_(stub_config(tmp_path / "target"), optimizer__pop_size=10, budget__evaluations=200)
    result = run(set_(cfg, budget__target=target))
    assert result.best_fitness >= target
    assert result.evaluations_requested == 30
    assert len(result.generations) == 3


def test_bad_budget_is_named(tmp_path):
    with pytest.raises(ConfigError, match="budget.evaluations=0"):
        check_config(set_(stub_config(tmp_path), budget__evaluations=0))
    with pytest.raises(ConfigError, match=r"problem.targets=\[0.5, 0.2\]"):
        check_config(set_(stub_config(tmp_path), problem__targets=[0.5, 0.2]))


def test_resample_draws_from_the_initial_distribution(tmp_path):
    """Every generation of ``resample`` is a fresh draw of reference + N(0, sigma x width),
    clipped to the box; ``random`` (uniform in the box) is not."""
    shares = {}
    for optimizer in ("resample", "random"):
        cfg = stub_config(tmp_path / optimizer, optimizer, problem="paper")
        set_(cfg, optimizer__pop_size=20, budget__evaluations=200)
        result = run(cfg)
        assert result.episodes_simulated == 200, "every draw is new: nothing is reused"
        gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
        width = gait.layout.upper - gait.layout.lower
        genes = _later_generations(cfg, tmp_path / optimizer)
        z = (genes - gait.reference()) / (float(cfg.gait.init.sigma) * width)
        lower, upper = gait.layout.lower, gait.layout.upper
        # Away from the clipped tails (some references sit on a bound: half their draws clip).
        inside = (np.abs(z) < 2.0) & (genes > lower) & (genes < upper)
        shares[optimizer] = np.mean(np.abs(z[inside]) < 1.0)
    # N(0, 1) restricted to |z| < 2: P(|z| < 1) / P(|z| < 2) = 0.6827 / 0.9545 = 0.715;
    # uniform over the box (|z| up to 2.5) restricted to |z| < 2: 0.5.
    assert shares["resample"] == pytest.approx(0.715, abs=0.02)
    assert shares["random"] == pytest.approx(0.5, abs=0.03)


def _later_generations(cfg, folder) -> np.ndarray:
    """The chromosomes of generations 2.. of a finished run, read from its checkpoint's cache
    (keyed by the genes' bytes, in the order they were first evaluated)."""
    from gaitbench.run import load_checkpoint

    _, progress = load_checkpoint(folder / "run" / "checkpoint.pkl")
    keys = list(progress.cache)[int(cfg.optimizer.pop_size) :]
    return np.array([np.frombuffer(key) for key in keys])


@pytest.mark.parametrize("optimizer", ["resample", "ga1"])
def test_interrupted_run_resumes_bit_identically(tmp_path, optimizer):
    def config(folder):
        cfg = stub_config(folder, optimizer)
        return set_(cfg, optimizer__pop_size=8, budget__evaluations=60)

    whole = run(config(tmp_path / "whole"))
    with pytest.raises(KeyboardInterrupt):
        run(config(tmp_path / "cut"), extra_plugins=[testing.InterruptAfter(3)])
    resumed = run(compose([f"resume={tmp_path / 'cut' / 'run'}"]))
    assert resumed.best_chromosome.tobytes() == whole.best_chromosome.tobytes()
    assert [e.fitness for e in resumed.evaluations] == [e.fitness for e in whole.evaluations]


def test_ga1_pairs_are_drawn_independently():
    """GA-1 as the paper says: two different parents per pair, pairs drawn with replacement,
    so parents are used unevenly; ``selection: random`` (pymoo's permutation) uses each once."""
    from gaitbench_plugins.genetic.operators import RandomPairSelection
    from pymoo.core.population import Population
    from pymoo.operators.selection.rnd import RandomSelection

    pop = Population.new(X=np.zeros((20, 3)), F=np.zeros((20, 1)))
    rng = np.random.default_rng(0)
    pairs = np.vstack(
        [
            RandomPairSelection().do(None, pop, 10, 2, to_pop=False, random_state=rng)
            for _ in range(500)
        ]
    )
    assert (pairs[:, 0] != pairs[:, 1]).all()
    uses = np.array(
        [np.bincount(block.ravel(), minlength=20) for block in pairs.reshape(500, 10, 2)]
    )
    # Each individual is a parent Binomial(10, 2/20 ... ) times: mean 1, variance ~0.9.
    assert uses.mean() == pytest.approx(1.0)
    assert uses.var() == pytest.approx(10 * 0.1 * 0.9, abs=0.1)
    permutation = RandomSelection().do(None, pop, 10, 2, to_pop=False, random_state=rng)
    assert sorted(permutation.ravel()) == list(range(20))


@pytest.mark.slow
def test_default_command_shows_optimisation(cli, tmp_path, store):
    """``python -m gaitbench optimizer=ga4 sim=drake``, shortened to 3 generations: the default
    problem's generation 1 does not walk, and the best-so-far rises over the generations."""
    from mlflow.tracking import MlflowClient

    out = cli(
        [
            "optimizer=ga4",
            "sim=drake",
            "seed=0",
            "budget.evaluations=60",
            "evaluator=serial",
            "finish.replay=false",
            f"tracker.tracking_uri={store}",
        ],
        tmp_path,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    client = MlflowClient(store)
    (run_,) = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    best = [m.value for m in client.get_metric_history(run_.info.run_id, schema.BEST)]
    assert len(best) == 3
    assert best[0] < 0.4, "generation 1 of the default problem should not walk"
    assert best[-1] > best[0]


@pytest.mark.parametrize("optimizer", ["random", "resample"])
def test_sampling_baselines_never_repeat_generation_one(tmp_path, optimizer):
    """On ``problem=uniform`` generation 1 is itself uniform in the box: random search's
    proposals must come from a stream of their own, not repeat it (every draw is new)."""
    cfg = set_(stub_config(tmp_path, optimizer), optimizer__pop_size=10, budget__evaluations=50)
    assert run(cfg).episodes_simulated == 50
