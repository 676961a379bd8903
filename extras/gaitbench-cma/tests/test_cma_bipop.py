"""optimizer=cma_bipop: the kit's contract, fmin2's restart schedule, the real run loop."""

import numpy as np
import pytest
from gaitbench_cma import CmaBipopConfig, make_cma_bipop
from gaitbench_cma.algorithm import BipopCMA

from gaitbench.testing import InterruptAfter, check_optimizer, stub_layout


@pytest.mark.parametrize("bipop", [True, False], ids=["bipop", "ipop"])
def test_passes_the_optimizer_contract(bipop):
    report = check_optimizer(make_cma_bipop, CmaBipopConfig(pop_size=6, bipop=bipop))
    assert report.not_resumable is None
    assert report.best_fitness > report.initial_best_fitness


def test_restarts_follow_fmin2_and_every_lambda_is_a_multiple_of_pop_size():
    """A tiny maxiter forces many restarts: IPOP doubles lambda per large run, BIPOP interleaves
    small runs (which do not count as restarts) and lambda is always a multiple of pop_size."""
    from gaitbench.run import GaitProblem

    layout = stub_layout(4)
    rng = np.random.default_rng(0)
    initial = rng.uniform(layout.lower, layout.upper, (4, layout.size))
    algorithm = BipopCMA(initial, 4, 0, sigma0=0.3, restarts=3, bipop=True, incpopsize=2)
    algorithm.setup(GaitProblem(layout), seed=0, verbose=False)
    runs = {}
    while (pop := algorithm.ask()) is not None:
        if algorithm.es is not None:
            algorithm.es.opts["maxiter"] = 2  # end every run after two generations
            runs[algorithm.run] = (algorithm.es.sp.popsize, algorithm.large_run)
        pop.set("F", np.linspace(1, 0, len(pop))[:, None])
        algorithm.tell(infills=pop)
    assert all(size % 4 == 0 for size, _ in runs.values())
    assert algorithm.run - algorithm.runs_with_small == 4, "the first run and 3 restarts"
    assert [size for size, is_large in runs.values() if is_large] == [8, 16, 32]
    assert algorithm.runs_with_small >= 1
    assert len(runs) == 4 + algorithm.runs_with_small


def test_resumes_bit_identically_in_the_run_loop(gaitbench_stub_run):
    overrides = ["optimizer=cma_bipop", "optimizer.pop_size=6", "budget.evaluations=40"]
    whole = gaitbench_stub_run(overrides, "whole")
    with pytest.raises(KeyboardInterrupt):
        gaitbench_stub_run(overrides, "cut", [InterruptAfter(3)])
    from gaitbench.config import compose
    from gaitbench.run import run

    resumed = run(compose([f"resume={whole.output_dir.parent.parent / 'cut' / 'run'}"]))
    assert resumed.evaluations_requested == 40
    assert [e.fitness for e in resumed.evaluations] == [e.fitness for e in whole.evaluations]
    assert resumed.best_chromosome.tobytes() == whole.best_chromosome.tobytes()


def test_the_first_run_starts_from_generation_one_and_is_told_it():
    """The first asks are generation 1; cma's first run starts at its mean with its spread as
    sigma, and generation 1 is told as its first generation (not its best as x0)."""
    from gaitbench import plugins
    from gaitbench.ask_tell import initial_distribution
    from gaitbench.config import compose
    from gaitbench.run import build_optimizer

    cfg = compose(["problem=paper", "optimizer=cma_bipop", "optimizer.pop_size=6"])
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    algorithm, initial = build_optimizer(cfg, gait)
    pop = algorithm.ask()
    assert np.array_equal(pop.get("X"), initial)
    pop.set("F", np.arange(6.0)[:, None])
    algorithm.tell(infills=pop)
    mean, sigma = initial_distribution(initial, gait.layout.lower, gait.layout.upper)
    es = algorithm.es
    assert np.allclose(es.x0, algorithm._unit(mean)) and es.sigma0 == sigma
    assert es.countiter == 1 and es.countevals == 6
    assert es.best.f == 0.0 and np.allclose(es.best.x, algorithm._unit(initial[0]))
