"""BIPOP-CMA-ES as an ask/tell :class:`gaitbench.ask_tell.AskTellAlgorithm`.

``cma.fmin2`` runs the restart loop itself and calls the objective; gaitbench owns evaluation,
so this module replays fmin2's restart scheme (``restarts``, ``incpopsize``, ``bipop``) around
``cma.CMAEvolutionStrategy``'s ask and tell. Two deviations, both so that the core's contract
holds: every lambda is rounded to a multiple of ``pop_size`` (a cma generation is handed out as
whole ``pop_size`` batches), and fmin2's ``np.random.uniform`` draws (small-run sigma and lambda)
and restart points come from a generator of the run's seed. Restarts start from a uniform point
of the box, as fmin2's documentation recommends for BIPOP; the first run starts from the problem's
initial distribution (generation 1's mean, and its spread as the step size,
:func:`gaitbench.ask_tell.initial_distribution`) and is told generation 1 as its first
generation, so it starts where the GAs do. Everything pickles: a run resumes bit-identically.
"""

from __future__ import annotations

from typing import Any

import cma
import numpy as np

from gaitbench.api import FloatArray
from gaitbench.ask_tell import AskTellAlgorithm, initial_distribution


class GeneratorNormal:
    """``randn(*shape)`` for cma from a seeded Generator (cma's own default uses the global
    ``np.random``, which would make a run depend on anything else drawing from it)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> FloatArray:
        return self.rng.standard_normal(shape)


class BipopCMA(AskTellAlgorithm):
    """CMA-ES in the unit box of the gene bounds, restarted as ``cma.fmin2`` restarts it."""

    def __init__(
        self,
        initial_population: FloatArray,
        pop_size: int,
        seed: int,
        sigma0: float,
        restarts: int,
        bipop: bool,
        incpopsize: int,
    ) -> None:
        super().__init__(initial_population, pop_size, seed)
        self.sigma0, self.restarts = sigma0, restarts
        self.bipop, self.incpopsize = bipop, incpopsize
        self.normal = GeneratorNormal(np.random.default_rng([seed, 1]))
        self.restart_rng = np.random.default_rng([seed, 2])
        self.es: Any = None
        #: The current cma generation (unit box), handed out ``pop_size`` rows at a time.
        self.solutions: list[FloatArray] = []
        self.handed_out = 0
        self.losses: list[float] = []
        # fmin2's restart bookkeeping.
        self.run = 0
        self.runs_with_small = 0
        self.small_evals: list[int] = []
        self.large_evals: list[int] = []
        self.run_evals = 0
        self.large_run = False
        self.maxiter0 = 0.0

    def start(self, lower: FloatArray, upper: FloatArray) -> None:
        """Nothing to build before the initial population's losses are known."""

    def _unit(self, x: FloatArray) -> FloatArray:
        return np.clip((x - self.lower) / (self.upper - self.lower), 0.0, 1.0)

    def _new_es(self, x0: FloatArray, sigma: float, popsize: int, maxiter: float | None) -> Any:
        options: dict[str, Any] = {
            "bounds": [0.0, 1.0],
            "popsize": popsize,
            "randn": self.normal,
            "seed": np.nan,  # cma would otherwise seed (and then use) the global np.random
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
        }
        if maxiter is not None:
            options["maxiter"] = maxiter
        self.run_evals = 0
        return cma.CMAEvolutionStrategy(x0, sigma, options)

    def _round(self, popsize: float) -> int:
        return max(1, round(popsize / self.pop_size)) * self.pop_size

    def _restart(self) -> bool:
        """Start the next run as fmin2 would; False once the restarts are used up."""
        (self.large_evals if self.large_run else self.small_evals).append(self.run_evals)
        self.run += 1
        if self.run - self.runs_with_small > self.restarts:
            return False
        sigma_factor = 1.0
        maxiter: float | None = None
        if not self.bipop:
            popsize = self.pop_size * self.incpopsize ** (self.run - self.runs_with_small)
        elif sum(self.small_evals) < max(1, sum(self.large_evals)):
            self.large_run = False
            self.runs_with_small += 1
            sigma_factor = 0.01 ** self.restart_rng.uniform()
            multiplier = self.incpopsize ** (self.run - self.runs_with_small)
            popsize = int(self.pop_size * multiplier ** (self.restart_rng.uniform() ** 2))
            popsize = self._round(popsize)
            # At least one generation: a run that stops before asking would count nothing.
            maxiter = max(1.0, min(self.maxiter0, 0.5 * sum(self.large_evals) / popsize))
        else:
            self.large_run = True
            popsize = self.pop_size * self.incpopsize ** (self.run - self.runs_with_small)
            maxiter = self.maxiter0
        x0 = self.restart_rng.uniform(0.0, 1.0, self.lower.size)
        self.es = self._new_es(x0, self.sigma0 * sigma_factor, self._round(popsize), maxiter)
        return True

    def propose(self, n: int) -> FloatArray | None:
        if self.handed_out == len(self.solutions):
            while self.es.stop():
                if not self._restart():
                    return None
            self.solutions = [np.asarray(x) for x in self.es.ask()]
            self.handed_out, self.losses = 0, []
        batch = np.array(self.solutions[self.handed_out : self.handed_out + n])
        self.handed_out += len(batch)
        return np.asarray(self.lower + batch * (self.upper - self.lower))

    def observe(self, chromosomes: FloatArray, losses: FloatArray) -> None:
        if self.es is None:  # the initial population: the first run's prior and first generation
            mean, sigma = initial_distribution(chromosomes, self.lower, self.upper)
            self.es = self._new_es(self._unit(mean), sigma, self.pop_size, None)
            self.maxiter0 = float(self.es.opts["maxiter"])
            self.es.ask()  # cma tells only after an ask; the points it told are generation 1's
            self.es.tell([self._unit(x) for x in chromosomes], [float(v) for v in losses])
            return
        self.losses += [float(loss) for loss in losses]
        if len(self.losses) == len(self.solutions):
            self.es.tell(self.solutions, self.losses)
            self.run_evals += len(self.losses)
