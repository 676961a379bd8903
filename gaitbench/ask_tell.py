"""A base for wrapping a library's own ask/tell optimiser as the pymoo ``Algorithm`` the core
drives, so that a plugin writes three methods instead of learning pymoo's internals.

The base already keeps the contract of :class:`gaitbench.api.OptimizerFactory`: it is built
with ``NoTermination``, its first ``ask()`` is the initial population, later asks are
``propose(pop_size)`` clipped to the bounds, and ``pop`` is the last evaluated batch.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population
from pymoo.core.termination import NoTermination
from pymoo.util.display.single import SingleObjectiveOutput

from gaitbench.api import FloatArray


def initial_distribution(
    initial_population: FloatArray, lower: FloatArray, upper: FloatArray
) -> tuple[FloatArray, float]:
    """The problem's initial distribution as every optimiser receives it, generation 1: its
    mean, and its spread as one step size in the unit box of the bounds (the root mean square
    over genes of each gene's standard deviation over its bound width; fixed genes left out).

    A library's mean and step size start from these rather than from the box centre or the
    best member, so no optimiser starts nearer a good gait than the GAs' shared population.
    """
    X = np.asarray(initial_population, dtype=np.float64)
    width = np.asarray(upper, dtype=np.float64) - np.asarray(lower, dtype=np.float64)
    free = width > 0
    spread = X[:, free].std(axis=0) / width[free]
    return X.mean(axis=0), float(np.sqrt(np.mean(spread**2)))


class AskTellAlgorithm(Algorithm):  # type: ignore[misc]  # pymoo ships no type information
    """Subclass and implement :meth:`start`, :meth:`propose` and :meth:`observe`.

    Draw every random number from generators seeded by ``self.seed`` and keep all state in
    attributes that pickle: the core checkpoints the algorithm after every generation.
    """

    def __init__(self, initial_population: FloatArray, pop_size: int, seed: int) -> None:
        super().__init__(termination=NoTermination(), output=SingleObjectiveOutput(), seed=seed)
        self.initial_population = np.array(initial_population, dtype=np.float64)
        self.pop_size = int(pop_size)
        self.lower = np.zeros(0)
        self.upper = np.zeros(0)

    # --- what a wrapper implements ----------------------------------------------------------

    def start(self, lower: FloatArray, upper: FloatArray) -> None:
        """Build the library's optimiser for the box ``[lower, upper]`` (called by ``setup``)."""
        raise NotImplementedError

    def propose(self, n: int) -> FloatArray | None:
        """``n`` new chromosomes, or ``None`` when the optimiser has nothing left to try."""
        raise NotImplementedError

    def observe(self, chromosomes: FloatArray, losses: FloatArray) -> None:
        """Losses (negated fitness, to minimise) of the first ``len(chromosomes)`` rows of the
        last proposal, or of the initial population (the first call). The core cuts the last
        generation to fit the budget, so fewer rows than were proposed may come back."""
        raise NotImplementedError

    # --- pymoo's side -----------------------------------------------------------------------

    def _setup(self, problem: Any, **kwargs: Any) -> None:
        self.lower = np.asarray(problem.xl, dtype=np.float64)
        self.upper = np.asarray(problem.xu, dtype=np.float64)
        self.start(self.lower, self.upper)

    def _initialize_infill(self) -> Any:
        return Population.new(X=self.initial_population.copy())

    def _initialize_advance(self, infills: Any = None, **kwargs: Any) -> None:
        self._observe(infills)

    def _infill(self) -> Any:
        proposed = self.propose(self.pop_size)
        if proposed is None or len(proposed) == 0:
            return None
        X = np.clip(np.asarray(proposed, dtype=np.float64), self.lower, self.upper)
        return Population.new(X=X)

    def _advance(self, infills: Any = None, **kwargs: Any) -> None:
        self._observe(infills)
        self.pop = infills

    def _observe(self, infills: Any) -> None:
        X = np.asarray(infills.get("X"), dtype=np.float64)
        losses = np.asarray(infills.get("F"), dtype=np.float64)[:, 0]
        self.observe(X, losses)
