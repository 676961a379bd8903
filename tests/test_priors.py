"""Equal priors: every optimiser starts from the problem's initial distribution, generation 1
(docs/optimizers.md, "Priors"): its first ask is the shared initial population, and a
library's mean and step size come from that population, not from its best member."""

import numpy as np
import pytest

from gaitbench import plugins
from gaitbench.ask_tell import initial_distribution
from gaitbench.config import compose
from gaitbench.run import build_optimizer


def first_generation(*overrides: str):
    """The optimiser of ``problem=paper`` as a run builds it, told its first ask; the
    initial population, and the genome a corner-seeking fitness ranks best in it."""
    cfg = compose(["problem=paper", "optimizer.pop_size=8", *overrides])
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    algorithm, initial = build_optimizer(cfg, gait)
    pop = algorithm.ask()
    X = np.asarray(pop.get("X"))
    assert np.array_equal(X, initial)
    fitness = -np.abs(X - gait.layout.upper).sum(axis=1)
    pop.set("F", -fitness[:, None])
    algorithm.tell(infills=pop)
    return algorithm, initial, X[int(np.argmax(fitness))], gait.layout


def test_initial_distribution_is_generation_ones_mean_and_spread():
    """On ``problem=paper`` (sigma 0.20 of each bound width around the reference) the spread
    is about 0.2 in the unit box; on ``problem=uniform`` about 1/sqrt(12)."""
    for problem, expected in (("paper", 0.20), ("uniform", 12**-0.5)):
        cfg = compose([f"problem={problem}"])
        gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
        X = gait.initial_population(200, np.random.default_rng(0))
        mean, spread = initial_distribution(X, gait.layout.lower, gait.layout.upper)
        assert np.array_equal(mean, X.mean(axis=0))
        assert spread == pytest.approx(expected, rel=0.15)


def test_pymoo_cmaes_starts_at_the_initial_mean_with_its_spread():
    algorithm, initial, best, layout = first_generation("optimizer=cmaes")
    mean, spread = initial_distribution(initial, layout.lower, layout.upper)
    assert np.array_equal(algorithm.x0.X, mean) and not np.array_equal(algorithm.x0.X, best)
    assert algorithm.sigma == spread
