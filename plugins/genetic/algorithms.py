"""Builders: a config plus the shared initial population -> a pymoo Algorithm for ask/tell.

Every builder returns an algorithm whose first ``ask()`` is the given initial population
(common random numbers across optimisers for one seed), constructed with ``seed`` so that
``setup(problem)`` alone is reproducible, drawing all randomness from pymoo's
``random_state``, and with ``NoTermination``: the core owns the budget, and pymoo's default
criteria (f/x tolerance over 30 generations) would otherwise finalise a stagnating GA-4.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from pymoo.algorithms.base.genetic import GeneticAlgorithm
from pymoo.algorithms.soo.nonconvex.de import DE
from pymoo.algorithms.soo.nonconvex.ga import GA, FitnessSurvival, comp_by_cv_and_fitness
from pymoo.algorithms.soo.nonconvex.pso import PSO
from pymoo.algorithms.soo.nonconvex.random_search import RandomSearch
from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.core.sampling import Sampling
from pymoo.core.termination import NoTermination
from pymoo.operators.selection.rnd import RandomSelection
from pymoo.operators.selection.tournament import TournamentSelection
from pymoo.util.display.single import SingleObjectiveOutput

from gaitbench import lineage
from gaitbench.genome import GeneLayout

from .budget import CutLastGeneration
from .config import GENE_KINDS, check_optimizer_config
from .operators import (
    GenerationalSurvival,
    PaperMating,
    PlaneBlockCrossover,
    RandomPairSelection,
    RandomPartsCrossover,
    RouletteWheelSelection,
    SingleGeneMutation,
)


def _container(cfg: Any) -> dict[str, Any]:
    node = cfg if isinstance(cfg, DictConfig) else OmegaConf.create(cfg)
    return OmegaConf.to_container(node, resolve=True)


def _initial_population(
    layout: GeneLayout, initial_population: np.ndarray, pop_size: int | None
) -> np.ndarray:
    """A checked copy; ``pop_size`` None means any number of rows is fine."""
    X = np.array(initial_population, dtype=float)
    if X.ndim != 2 or X.shape[1] != layout.size or len(X) == 0:
        raise ValueError(
            f"initial population has shape {X.shape}; this gait model needs (n, {layout.size})"
        )
    if pop_size is not None and len(X) != pop_size:
        raise ValueError(f"initial population has {len(X)} rows; optimizer.pop_size is {pop_size}")
    if not np.isfinite(X).all():
        raise ValueError("initial population has non-finite genes")
    outside = (X < layout.lower) | (X > layout.upper)
    if outside.any():
        gene = layout.names[int(np.flatnonzero(outside.any(axis=0))[0])]
        raise ValueError(
            f"initial population is outside the bounds of gene {gene!r} (and maybe more)"
        )
    return X


def build_genetic(
    cfg: Any, layout: GeneLayout, initial_population: np.ndarray, seed: int
) -> GeneticAlgorithm:
    """GA-1..GA-4 as pymoo's GeneticAlgorithm with the operators the config names."""
    check_optimizer_config(cfg)
    c = _container(cfg)
    unknown = sorted(set(layout.kinds) - set(GENE_KINDS))
    if unknown:
        raise ValueError(f"gene layout has kinds {unknown}; mutation scales exist for {GENE_KINDS}")
    X0 = _initial_population(layout, initial_population, c["pop_size"])
    selection = {
        "roulette": RouletteWheelSelection,
        "random_pairs": RandomPairSelection,
        "random": RandomSelection,
    }[c["selection"]]()
    cross = c["crossover"]
    if cross["name"] == "plane_block":
        crossover = PlaneBlockCrossover(layout.plane_mask("sagittal"), prob=cross["prob"])
    else:
        crossover = RandomPartsCrossover(swap_prob=cross["swap_prob"], prob=cross["prob"])
    mut = c["mutation"]
    mutation = SingleGeneMutation(
        layout.kinds, rate=mut["rate"], draw=mut["draw"], scale=mut["scale"]
    )
    survival = FitnessSurvival() if c["survival"] == "elitist" else GenerationalSurvival()
    return GeneticAlgorithm(
        termination=NoTermination(),
        pop_size=c["pop_size"],
        sampling=X0,
        mating=PaperMating(selection, crossover, mutation, duplicates=c["eliminate_duplicates"]),
        survival=survival,
        # Duplicates are handled in mating only: the shared initial population stays whole.
        eliminate_duplicates=False,
        output=SingleObjectiveOutput(),
        seed=seed,
    )


def compare_by_cv_and_fitness(pop, P, random_state=None, **kwargs):
    """pymoo GA's default tournament comparison, as a module-level (picklable) function.

    pymoo's own is wrapped by a local decorator function that pickle cannot name, and the core
    pickles the algorithm into a checkpoint after every generation.
    """
    return comp_by_cv_and_fitness(pop, P, random_state=random_state, **kwargs)


class CutPSO(CutLastGeneration, PSO):
    """pymoo's PSO, accepting a last generation cut to fit the budget."""


class InitialThenRandomSearch(RandomSearch):
    """Random search: the given population first, then ``pop_size`` draws of ``sampling``."""

    def __init__(
        self,
        initial_population: np.ndarray,
        pop_size: int,
        sampling: Sampling,
        seed: int | None = None,
        **kwargs: Any,
    ):
        super().__init__(n_points_per_iteration=pop_size, sampling=sampling, seed=seed, **kwargs)
        self.initial_population = initial_population

    def _initialize_infill(self):
        return Population.new(X=self.initial_population.copy())

    def _infill(self):
        infills = super()._infill()
        for individual in infills:
            lineage.label(individual, "sampled")
        return infills


class LabelledDE(DE):
    """pymoo's DE, each trial labelled with its target vector (the member it may replace).

    The base and difference vectors stay inside pymoo's ``Variant.do``, so they are not
    recorded.
    """

    def _infill(self):
        infills = super()._infill()
        targets = self.pop[infills.get("index")]
        for individual, target in zip(infills, targets, strict=True):
            lineage.label(individual, "de_trial", parents=[target.get(lineage.ID_KEY)])
        return infills


class InitialDistributionSampling(Sampling):
    """Draws with ``sample(n, rng)`` from a generator of its own, seeded from ``(seed, 1)``.

    Not pymoo's ``random_state``: that starts from ``seed`` exactly as the core's draw of
    generation 1 does, so the first resample (or, on a problem whose generation 1 is uniform
    in the box, the first random search) would repeat generation 1 gene for gene.
    """

    def __init__(self, sample: Callable[[int, np.random.Generator], np.ndarray], seed: int):
        super().__init__()
        self.sample = sample
        self.rng = np.random.default_rng([seed, 1])

    def _do(self, problem, n_samples, *args, **kwargs):
        return np.asarray(self.sample(n_samples, self.rng), dtype=float)


@dataclass(frozen=True)
class UniformInBox:
    """Uniform draws within the gene bounds (random search's proposal), as a picklable callable."""

    lower: np.ndarray
    upper: np.ndarray

    def __call__(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(self.lower, self.upper, size=(n, len(self.lower)))


def build_resample(
    cfg: Any,
    layout: GeneLayout,
    initial_population: np.ndarray,
    seed: int,
    sample: Callable[[int, np.random.Generator], np.ndarray],
) -> Algorithm:
    """The shared initial population, then ``pop_size`` new draws from its distribution per
    generation: selection-free, so any GA that does not beat it gains nothing from evolution."""
    check_optimizer_config(cfg)
    c = _container(cfg)
    X0 = _initial_population(layout, initial_population, c["pop_size"])
    algorithm = InitialThenRandomSearch(
        X0,
        c["pop_size"],
        seed=seed,
        sampling=InitialDistributionSampling(sample, seed),
        **c["options"],
    )
    algorithm.termination = NoTermination()
    return algorithm


def build_baseline(
    cfg: Any, layout: GeneLayout, initial_population: np.ndarray, seed: int
) -> Algorithm:
    """pymoo's GA, DE, PSO, CMA-ES or random search, started from the shared population."""
    check_optimizer_config(cfg)
    c = _container(cfg)
    plugin, pop_size, options = c["plugin"], c["pop_size"], c["options"]
    if plugin == "pymoo_cmaes":
        # Imported here: the cma package pulls in scipy.stats, seconds of start-up for every run.
        from .cmaes import SeededCMAES

        X0 = _initial_population(layout, initial_population, None)
        algorithm = SeededCMAES(X0, seed=seed, pop_size=pop_size, **options)
    elif plugin == "random_search":
        X0 = _initial_population(layout, initial_population, None)
        uniform = InitialDistributionSampling(UniformInBox(layout.lower, layout.upper), seed)
        algorithm = InitialThenRandomSearch(X0, pop_size, seed=seed, sampling=uniform, **options)
    else:
        X0 = _initial_population(layout, initial_population, pop_size)
        if plugin == "pymoo_ga":
            options.setdefault("selection", TournamentSelection(compare_by_cv_and_fitness))
        classes = {"pymoo_ga": GA, "pymoo_de": LabelledDE, "pymoo_pso": CutPSO}
        algorithm = classes[plugin](pop_size=pop_size, sampling=X0, seed=seed, **options)
    # GA and DE set their default termination in __init__, after any argument.
    algorithm.termination = NoTermination()
    return algorithm


@dataclass
class AskTellTrace:
    """What one ask/tell run saw: per generation, the asked genomes and their fitness."""

    asked: list[np.ndarray] = field(default_factory=list)
    fitness: list[np.ndarray] = field(default_factory=list)
    #: Fitness of the algorithm's population after each tell (its survivors).
    population_fitness: list[np.ndarray] = field(default_factory=list)

    @property
    def best(self) -> float:
        """Best fitness of any evaluated genome."""
        return float(max(f.max() for f in self.fitness))


def run_ask_tell(
    algorithm: Algorithm,
    problem: Problem,
    fitness: Callable[[np.ndarray], np.ndarray],
    budget: int,
    seed: int,
) -> AskTellTrace:
    """Drive ``algorithm`` exactly as gaitbench's core does, minus simulation, cache and hooks.

    ``fitness`` maps genomes (n, n_var) to fitness values to maximise; pymoo is told ``-fitness``.
    Stops when ``budget`` evaluations are spent or the algorithm has nothing more to ask.
    """
    algorithm.setup(problem, termination=NoTermination(), seed=seed)
    trace = AskTellTrace()
    evaluations = 0
    while evaluations < budget and algorithm.has_next():
        pop = algorithm.ask()
        if pop is None or len(pop) == 0:
            break
        X = pop.get("X")
        f = np.asarray(fitness(X), dtype=float)
        pop.set("F", -f[:, None])
        algorithm.tell(infills=pop)
        evaluations += len(pop)
        trace.asked.append(X)
        trace.fitness.append(f)
        trace.population_fitness.append(-algorithm.pop.get("F")[:, 0])
    return trace
