"""A Nevergrad optimiser as an ask/tell :class:`gaitbench.ask_tell.AskTellAlgorithm`.

The parametrization is an ``ng.p.Array`` bounded by the gene bounds, its random state seeded
from the run's seed, centred on the initial population's mean with its per-gene spread as the
mutation sigma (not Nevergrad's box centre and a sixth of the width: the box centre is the
reference gait). The initial population enters through ``suggest`` (every optimiser
supports it, unlike telling points it never asked for), so it counts towards Nevergrad's
budget like every other ask. Some optimisers also draw from the global ``np.random`` (NGOpt's
MetaModel builds unseeded helper optimisers), so every call into Nevergrad runs with a global
state of this run's own, put back afterwards: runs are reproducible and, pickled whole,
resume bit-identically.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import nevergrad as ng
import numpy as np
from nevergrad.optimization import metamodel, optimizerlib

from gaitbench.api import FloatArray
from gaitbench.ask_tell import AskTellAlgorithm


def _numpy_refuses_float_of_1d() -> bool:
    try:
        float(np.ones(1))
    except TypeError:
        return True
    return False


def _tolerate_numpy_scalar_conversion(learn: Callable[..., Any]) -> Callable[..., Any]:
    """nevergrad 1.0.12's MetaModel calls ``float()`` on a 1-element array, which numpy >= 2.4
    refuses with TypeError, crashing NGOpt once its surrogate starts (after (d+1)(d+2)/2
    evaluations). Turn that into ``MetaModelFailure``, on which MetaModel asks its inner
    optimiser instead: what it does whenever the surrogate cannot help."""

    def learn_on_k_best(*args: Any, **kwargs: Any) -> Any:
        try:
            return learn(*args, **kwargs)
        except TypeError as error:
            if "0-dimensional" not in str(error):
                raise
            raise metamodel.MetaModelFailure(str(error)) from error

    return learn_on_k_best


if _numpy_refuses_float_of_1d() and not hasattr(optimizerlib.learn_on_k_best, "__wrapped__"):
    optimizerlib.learn_on_k_best = _tolerate_numpy_scalar_conversion(optimizerlib.learn_on_k_best)
    optimizerlib.learn_on_k_best.__wrapped__ = metamodel.learn_on_k_best


class NevergradAlgorithm(AskTellAlgorithm):
    def __init__(
        self, initial_population: FloatArray, pop_size: int, seed: int, method: str, budget: int
    ) -> None:
        super().__init__(initial_population, pop_size, seed)
        self.method, self.budget = method, budget
        self.optimizer: Any = None
        self.pending: list[Any] = []
        self.global_state = np.random.RandomState([seed, 4]).get_state()

    @contextmanager
    def _own_global_random_state(self) -> Iterator[None]:
        caller = np.random.get_state()
        np.random.set_state(self.global_state)
        try:
            yield
        finally:
            self.global_state = np.random.get_state()
            np.random.set_state(caller)

    def start(self, lower: FloatArray, upper: FloatArray) -> None:
        with self._own_global_random_state():
            mean = self.initial_population.mean(axis=0)
            spread = self.initial_population.std(axis=0)
            parametrization = ng.p.Array(init=mean, lower=lower, upper=upper)
            # A gene generation 1 does not vary keeps Nevergrad's own sigma, a sixth of its width.
            parametrization.set_mutation(sigma=np.where(spread > 0, spread, (upper - lower) / 6))
            parametrization.random_state = np.random.RandomState(self.seed)
            self.optimizer = ng.optimizers.registry[self.method](
                parametrization=parametrization, budget=self.budget, num_workers=self.pop_size
            )

    def propose(self, n: int) -> FloatArray | None:
        with self._own_global_random_state():
            self.pending = [self.optimizer.ask() for _ in range(n)]
        return np.array([candidate.value for candidate in self.pending], dtype=np.float64)

    def observe(self, chromosomes: FloatArray, losses: FloatArray) -> None:
        with self._own_global_random_state():
            if not self.pending:  # the initial population
                for x, loss in zip(chromosomes, losses, strict=True):
                    self.optimizer.suggest(x)
                    self.optimizer.tell(self.optimizer.ask(), float(loss))
                return
            for candidate, loss in zip(self.pending, losses, strict=False):
                self.optimizer.tell(candidate, float(loss))
            self.pending = []
