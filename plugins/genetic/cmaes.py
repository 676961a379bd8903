"""CMA-ES started from the shared initial population's distribution, drawing its normals from
pymoo's RNG.

A module of its own because importing ``cma`` costs seconds (it imports scipy.stats).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.algorithms.base.local import LocalSearch
from pymoo.algorithms.soo.nonconvex.cmaes import CMAES
from pymoo.core.individual import Individual
from pymoo.core.initialization import Initialization

from gaitbench import lineage
from gaitbench.api import NotResumable
from gaitbench.ask_tell import initial_distribution

from .budget import CutLastGeneration


class GeneratorNormal:
    """``randn(lam, n)`` for the cma package, drawn from pymoo's Generator.

    cma otherwise seeds and samples the global ``np.random`` (and treats seed 0 as "use the
    clock"), which would make CMA-ES runs depend on anything else using that global state.
    """

    def __init__(self, random_state: np.random.Generator) -> None:
        self.random_state = random_state

    def __call__(self, *shape: int) -> np.ndarray:
        return self.random_state.standard_normal(shape)


class StartAtInitialDistribution(LocalSearch):
    """x0 and sigma from the evaluated first generation's distribution (its mean and spread,
    in the unit box pymoo's CMA-ES normalises to), not its best member: sits between
    ``CMAES`` and ``LocalSearch``, which would set x0 to the best before cma starts."""

    def _initialize_advance(self, infills=None, **kwargs):
        super()._initialize_advance(infills=infills, **kwargs)
        mean, self.sigma = initial_distribution(infills.get("X"), self.problem.xl, self.problem.xu)
        self.x0 = Individual(X=mean)


class SeededCMAES(CutLastGeneration, CMAES, StartAtInitialDistribution):
    """pymoo's CMA-ES whose first generation is the given population, evaluated, and whose
    x0 and sigma are that population's mean and spread (pymoo runs cma's own loop, so the
    population cannot be told to it as its first generation)."""

    def __init__(self, initial_population: np.ndarray, seed: int | None = None, **kwargs: Any):
        super().__init__(**kwargs)
        self.initialization = Initialization(initial_population)
        self.n_sample_points = len(initial_population)
        self.seed = seed

    def __setstate__(self, state: dict[str, Any]) -> None:
        raise NotResumable(
            "optimizer=cmaes cannot resume: pymoo's CMA-ES runs cma in a generator, which does "
            "not pickle; start the run again (optimizer=cma_bipop, from extras/, resumes)"
        )

    def _setup(self, problem, **kwargs):
        super()._setup(problem, **kwargs)
        self.options["seed"] = np.nan
        self.options["randn"] = GeneratorNormal(self.random_state)

    def _infill(self):
        infills = super()._infill()
        for individual in infills:
            lineage.label(individual, "sampled")
        return infills
