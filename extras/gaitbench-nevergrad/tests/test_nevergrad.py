"""optimizer=nevergrad: the kit's contract for several methods, the exact budget, the run loop."""

import numpy as np
import pytest
from gaitbench_nevergrad import NevergradConfig, check_method, make_nevergrad

from gaitbench.testing import InterruptAfter, check_optimizer


@pytest.mark.parametrize("method", ["NGOpt", "TwoPointsDE", "CMA", "PSO"])
def test_passes_the_optimizer_contract(method):
    """NGOpt included, past the point (45 evaluations on 8 genes) where its MetaModel starts
    its surrogate, which nevergrad 1.0.12 cannot do on numpy >= 2.4 without the shim."""
    report = check_optimizer(
        make_nevergrad, NevergradConfig(pop_size=6, method=method), generations=10
    )
    assert report.not_resumable is None
    assert report.evaluations > 45


def test_unknown_method_is_refused_with_a_guess():
    with pytest.raises(ValueError, match="did you mean NGOpt"):
        check_method("NGOpz")


def test_leaves_the_global_random_state_alone():
    """NGOpt's helpers draw from np.random: they get a state of the run's own, not the caller's."""
    from omegaconf import OmegaConf

    from gaitbench.run import GaitProblem
    from gaitbench.testing import stub_fitness, stub_layout

    layout = stub_layout()
    initial = np.random.default_rng(0).uniform(layout.lower, layout.upper, (5, layout.size))
    cfg = OmegaConf.structured(NevergradConfig(pop_size=5))
    algorithm = make_nevergrad(cfg, layout, initial, 0, budget=60)  # imports nevergrad, which
    np.random.seed(5)  # draws from np.random on import: that is before this test's seed
    expected = np.random.random()
    np.random.seed(5)
    algorithm.setup(GaitProblem(layout), seed=0, verbose=False)
    for _ in range(12):
        pop = algorithm.ask()
        pop.set("F", -stub_fitness(layout, pop.get("X"))[:, None])
        algorithm.tell(infills=pop)
    assert np.random.random() == expected


def test_nevergrad_is_told_the_exact_budget(gaitbench_stub_run):
    from gaitbench.run import load_checkpoint

    result = gaitbench_stub_run(
        ["optimizer=nevergrad", "optimizer.pop_size=5", "budget.evaluations=23"], "whole"
    )
    assert result.evaluations_requested == 23
    _, progress = load_checkpoint(result.output_dir / "checkpoint.pkl")
    optimizer = progress.algorithm.optimizer
    assert optimizer.budget == 23 and optimizer.num_workers == 5
    assert optimizer.num_tell == 23


def test_resumes_bit_identically_in_the_run_loop(gaitbench_stub_run, tmp_path):
    from gaitbench.config import compose
    from gaitbench.run import run

    overrides = ["optimizer=nevergrad", "optimizer.pop_size=6", "budget.evaluations=40"]
    whole = gaitbench_stub_run(overrides, "whole")
    with pytest.raises(KeyboardInterrupt):
        gaitbench_stub_run(overrides, "cut", [InterruptAfter(3)])
    resumed = run(compose([f"resume={tmp_path / 'cut' / 'run'}"]))
    assert [e.fitness for e in resumed.evaluations] == [e.fitness for e in whole.evaluations]
    assert resumed.best_chromosome.tobytes() == whole.best_chromosome.tobytes()


def test_starts_from_generation_one_not_the_box_centre():
    """The first asks are generation 1, suggested; the parametrization is centred on its mean
    with its per-gene spread as sigma (the box centre is the reference gait)."""
    from gaitbench import plugins
    from gaitbench.config import compose
    from gaitbench.run import build_optimizer

    cfg = compose(["problem=paper", "optimizer=nevergrad", "optimizer.pop_size=6"])
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    algorithm, initial = build_optimizer(cfg, gait)
    pop = algorithm.ask()
    assert np.array_equal(pop.get("X"), initial)
    pop.set("F", -np.arange(6.0)[:, None])
    algorithm.tell(infills=pop)
    parametrization = algorithm.optimizer.parametrization
    assert np.array_equal(parametrization.value, initial.mean(axis=0))
    assert np.array_equal(parametrization.sigma.value, initial.std(axis=0))
    assert algorithm.optimizer.num_tell == 6
    centre = (gait.layout.lower + gait.layout.upper) / 2
    assert not np.array_equal(parametrization.value, centre)
