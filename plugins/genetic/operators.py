"""The paper's GA operators (Salehi et al. 2018, Sect. 2.2) as pymoo 0.6.2 operators.

Each class overrides only ``_do`` and draws every random number from the ``random_state``
that pymoo passes down (never the global ``np.random``), so a run is a function of its seed.
Each also tells the mating's :class:`gaitbench.lineage.MatingRecord` what it did (which genes
came from which parent, which gene was redrawn), drawing nothing for it, so recording never
changes a run. pymoo minimises, so ``F`` is the negated fitness throughout.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from pymoo.core.crossover import Crossover
from pymoo.core.duplicate import DefaultDuplicateElimination
from pymoo.core.mating import Mating
from pymoo.core.mutation import Mutation
from pymoo.core.selection import Selection
from pymoo.core.survival import Survival

from gaitbench import lineage


def roulette_probabilities(F: np.ndarray) -> np.ndarray:
    """Selection probability of each individual, from pymoo's objective ``F`` (= -fitness).

    Fitness-proportionate on ``f = -F``. The paper's fitness (Eq. 3) is >= 0 and is used as is;
    if any ``f`` is negative, all are shifted up by ``-min(f)`` so the worst weighs 0, as a
    zero-fitness individual does unshifted. Non-finite fitness weighs 0. If every weight is 0
    (all fitness zero, e.g. every walker fell at once, or all equal and negative) the wheel is
    uniform.
    """
    f = -np.asarray(F, dtype=float).reshape(len(F), -1)[:, 0]
    finite = np.isfinite(f)
    weights = np.zeros_like(f)
    if finite.any():
        weights[finite] = f[finite] - min(0.0, f[finite].min())
    total = weights.sum()
    if total <= 0.0:
        return np.full(len(f), 1.0 / len(f))
    return weights / total


class RouletteWheelSelection(Selection):
    """Each parent drawn independently with :func:`roulette_probabilities` (with replacement)."""

    def _do(self, problem, pop, n_select, n_parents, *args, random_state=None, **kwargs):
        lineage.recorder(kwargs).selected("roulette")
        p = roulette_probabilities(pop.get("F"))
        return random_state.choice(len(pop), size=(n_select, n_parents), p=p)


class RandomPairSelection(Selection):
    """GA-1 as the paper words it: "selects two individuals by random ... until the maximum
    population size is reached". Each pair is drawn independently: two different individuals,
    with replacement across pairs, so some parents mate twice and others never.

    pymoo's ``RandomSelection`` (``selection: random``) instead walks a random permutation, so
    every individual is a parent exactly once; with complementary children and no selection
    pressure that keeps the multiset of values at every gene, i.e. resampling the population.
    """

    def _do(self, problem, pop, n_select, n_parents, *args, random_state=None, **kwargs):
        lineage.recorder(kwargs).selected("random_pairs")
        keys = random_state.random((n_select, len(pop)))
        return np.argsort(keys, axis=1)[:, :n_parents]


class RandomPartsCrossover(Crossover):
    """The paper's "swaps random parts": uniform crossover of two parents into two children.

    Each gene, independently with probability ``swap_prob``, is swapped between the parents; the
    swapped genes need not be contiguous (chromosome order is only a naming convention). The two
    children are complements: at every locus one holds parent 1's gene and the other parent 2's.
    """

    def __init__(self, swap_prob: float = 0.5, prob: float = 1.0) -> None:
        super().__init__(n_parents=2, n_offsprings=2, prob=prob)
        self.swap_prob = swap_prob

    def _do(self, problem, X, *args, random_state=None, **kwargs):
        _, n_matings, n_var = X.shape
        swap = random_state.random((n_matings, n_var)) < self.swap_prob
        return _swap(X, swap, "random_parts", kwargs)


class PlaneBlockCrossover(Crossover):
    """GA-3's crossover: swap all sagittal-plane genes (or all frontal ones) as one block.

    Swapping either block yields the same two children, (sagittal of 1, frontal of 2) and
    (sagittal of 2, frontal of 1); which block is swapped is drawn per mating only so that
    neither parent's sagittal genes are favoured when an odd population truncates a pair.
    """

    def __init__(self, sagittal: np.ndarray, prob: float = 1.0) -> None:
        super().__init__(n_parents=2, n_offsprings=2, prob=prob)
        self.sagittal = np.asarray(sagittal, dtype=bool)

    def _do(self, problem, X, *args, random_state=None, **kwargs):
        _, n_matings, _ = X.shape
        sagittal_block = random_state.random(n_matings) < 0.5
        swap = np.where(sagittal_block[:, None], self.sagittal, ~self.sagittal)
        return _swap(X, swap, "plane_block", kwargs)


def _swap(X: np.ndarray, swap: np.ndarray, kind: str, kwargs: dict) -> np.ndarray:
    """Two complementary children; child 0 takes parent 1's gene where ``swap``."""
    children = X.copy()
    children[0][swap] = X[1][swap]
    children[1][swap] = X[0][swap]
    lineage.recorder(kwargs).crossed(kind, np.stack([swap, ~swap]))
    return children


def n_mutants(n_offspring: int, rate: float) -> int:
    """How many of ``n_offspring`` children mutate: ``rate * n`` rounded half up (20 -> 2, 5 -> 1).

    Half up rather than Python's half-to-even, so 10 % of 5 or 15 children is 1 or 2, not 0 or 2.
    """
    return math.floor(rate * n_offspring + 0.5 + 1e-9)


class SingleGeneMutation(Mutation):
    """Exactly :func:`n_mutants` distinct children each change one randomly chosen gene.

    ``draw="uniform"`` redraws the gene uniformly within its bounds (the paper's "changes a
    single gen by random"); ``draw="gaussian"`` adds a normal step of ``scale[kind]`` times the
    gene's bound width, clipped to the bounds. Genes with equal bounds are never chosen.
    """

    def __init__(
        self,
        kinds: Sequence[str],
        rate: float = 0.1,
        draw: str = "uniform",
        scale: Mapping[str, float] | None = None,
    ) -> None:
        super().__init__(prob=1.0)
        if draw not in ("uniform", "gaussian"):
            raise ValueError(f"mutation draw {draw!r}; allowed: uniform, gaussian")
        self.rate = rate
        self.draw = draw
        scale = dict(scale or {})
        missing = sorted(set(kinds) - set(scale)) if draw == "gaussian" else []
        if missing:
            raise ValueError(f"gaussian mutation has no scale for gene kinds {missing}")
        self.scale = np.array([scale.get(kind, 0.0) for kind in kinds], dtype=float)

    def _do(self, problem, X, *args, random_state=None, **kwargs):
        X = np.array(X, dtype=float)
        rows = random_state.choice(len(X), size=n_mutants(len(X), self.rate), replace=False)
        genes = self.redraw(problem, X, rows, random_state)
        lineage.recorder(kwargs).mutated_genes(self.draw, rows[: len(genes)], genes)
        return X

    def redraw(
        self, problem: Any, X: np.ndarray, rows: np.ndarray, random_state: np.random.Generator
    ) -> np.ndarray:
        """Change one random gene of each row in ``rows`` of ``X``, in place; return which
        (none if no gene is free)."""
        xl, xu = problem.bounds()
        free = np.flatnonzero(xu > xl)
        if len(rows) == 0 or len(free) == 0:
            return np.zeros(0, dtype=int)
        genes = random_state.choice(free, size=len(rows))
        if self.draw == "uniform":
            values = random_state.uniform(xl[genes], xu[genes])
        else:
            sigma = self.scale[genes] * (xu[genes] - xl[genes])
            values = X[rows, genes] + random_state.normal(0.0, 1.0, len(rows)) * sigma
        X[rows, genes] = np.clip(values, xl[genes], xu[genes])
        return genes


class GenerationalSurvival(Survival):
    """Children replace their parents (GA-1..GA-3).

    pymoo's GeneticAlgorithm merges parents and children before survival, so the children are
    recognised as the individuals of ``algorithm.off`` (the population just told). If duplicate
    elimination left fewer children than ``n_survive``, the best parents fill the gap.
    """

    def __init__(self) -> None:
        super().__init__(filter_infeasible=False)

    def _do(self, problem, pop, *args, n_survive=None, algorithm=None, **kwargs):
        if algorithm is None or algorithm.off is None:
            raise ValueError(
                "generational survival needs the algorithm's offspring (algorithm.off)"
            )
        offspring = set(algorithm.off)
        is_child = np.array([individual in offspring for individual in pop])
        parents = np.flatnonzero(~is_child)
        parents = parents[np.argsort(pop[parents].get("F")[:, 0], kind="stable")]
        return pop[np.concatenate([np.flatnonzero(is_child), parents])[:n_survive]]


class PaperMating(Mating):
    """Selection, crossover, then mutation on exactly ``n_offsprings`` children.

    pymoo's Mating mutates the whole crossover batch and truncates afterwards, which would break
    the exact mutation count for odd populations; here the batch is truncated first.

    ``duplicates`` decides what happens to a child equal to a current member or to an earlier
    child: ``none`` keeps it (the paper; a fitness cache makes clones cheap), ``pymoo`` drops it
    and mates again for the missing ones (pymoo's DefaultDuplicateElimination; a collapsed
    population may then yield fewer children), ``mutate`` gives it one more single-gene change,
    repeated until it is distinct, so every generation brings ``n_offsprings`` new genomes.
    """

    def __init__(
        self,
        selection: Selection,
        crossover: Crossover,
        mutation: SingleGeneMutation,
        duplicates: str = "none",
    ) -> None:
        if duplicates not in ("none", "pymoo", "mutate"):
            raise ValueError(f"duplicates {duplicates!r}; allowed: none, pymoo, mutate")
        elimination = DefaultDuplicateElimination() if duplicates == "pymoo" else None
        super().__init__(selection, crossover, mutation, eliminate_duplicates=elimination)
        self.duplicates = duplicates
        self.detector = DefaultDuplicateElimination()
        #: Matings so far in this run: each child's ``mating`` number in the lineage.
        self.matings = 0

    def do(self, problem, pop, n_offsprings, random_state=None, **kwargs):
        if self.duplicates != "mutate":
            return super().do(problem, pop, n_offsprings, random_state=random_state, **kwargs)
        off = self._do(problem, pop, n_offsprings, random_state=random_state, **kwargs)
        for _ in range(self.n_max_iterations):
            _, _, clones = self.detector.do(off, pop, return_indices=True)
            if not clones:
                break
            X = off.get("X")
            genes = self.mutation.redraw(problem, X, np.asarray(clones), random_state)
            off.set("X", X)
            for row, gene in zip(clones, genes, strict=False):
                lineage.add_mutations(off[row], self.mutation.draw, [gene])
        return off

    def _do(self, problem, pop, n_offsprings, parents=None, random_state=None, **kwargs):
        n_matings = math.ceil(n_offsprings / self.crossover.n_offsprings)
        # pymoo's own selections do not name themselves: their class name stands in.
        record = lineage.MatingRecord(selection=type(self.selection).__name__)
        kwargs[lineage.KWARG] = record
        parents = self.selection(
            problem,
            pop,
            n_matings,
            n_parents=self.crossover.n_parents,
            random_state=random_state,
            **kwargs,
        )
        off = self.crossover(problem, parents, random_state=random_state, **kwargs)
        off = off[:n_offsprings]
        crossed = off.get("X")
        off = self.mutation(problem, off, random_state=random_state, **kwargs)
        record.label(parents, crossed, off, first_mating=self.matings)
        self.matings += n_matings
        return off
