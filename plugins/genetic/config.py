"""The genetic plugin's schemas (``genetic_schema``, ``baseline_schema``), their allowed values
and their check: no pymoo, so the plugin module and the algorithms both read them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import DictConfig, OmegaConf

from gaitbench.api import OptimizerConfig

#: Allowed values of the string-valued options of the genetic plugin.
#: ``random_pairs``: each pair drawn independently (the paper's GA-1); ``random``: pymoo's
#: permutation, each individual a parent exactly once (docs/optimizers.md).
SELECTIONS = ("random_pairs", "random", "roulette")
CROSSOVERS = ("random_parts", "plane_block")
SURVIVALS = ("generational", "elitist")
DRAWS = ("uniform", "gaussian")
DUPLICATES = ("none", "pymoo", "mutate")
GENE_KINDS = ("poly", "A", "B", "C")

#: Registered baseline plugin names -> what they build.
BASELINES = {
    "pymoo_ga": "pymoo's GA with its default operators",
    "pymoo_de": "pymoo's differential evolution",
    "pymoo_pso": "pymoo's particle swarm optimisation",
    "pymoo_cmaes": "pymoo's CMA-ES (cma package), x0 and sigma from the initial population",
    "random_search": "uniform random samples within the gene bounds",
    "resample": "the null baseline: every generation drawn anew from the initial distribution",
}


@dataclass
class CrossoverConfig:
    """Which crossover, and how often it applies."""

    #: ``random_parts``: each gene swapped between the two children with ``swap_prob``;
    #: ``plane_block`` (GA-3): all sagittal-plane genes, or all frontal ones, swapped as one
    #: block.
    name: str = "random_parts"
    #: Share of selected pairs that are crossed (the rest pass as copies); the paper crosses all.
    prob: float = 1.0
    #: ``random_parts`` only: the chance that each gene is swapped between the two children.
    swap_prob: float = 0.5


@dataclass
class MutationScale:
    """Gaussian step per gene kind, as a fraction of that gene's bound width."""

    #: The polynomial coefficients' step.
    poly: float = 0.1
    #: The Fourier series' constant terms' step.
    A: float = 0.1
    #: The Fourier sine amplitudes' step.
    B: float = 0.1
    #: The Fourier cosine amplitudes' step.
    C: float = 0.1


@dataclass
class MutationConfig:
    """The paper's mutation: ``rate`` of the new population, one gene each."""

    #: Share of the new population that is mutated, one gene each.
    rate: float = 0.1
    #: ``uniform``: redraw the gene within its bounds (paper); ``gaussian``: step, clipped.
    draw: str = "uniform"
    #: ``gaussian`` only: the step per gene kind.
    scale: MutationScale = field(default_factory=MutationScale)


@dataclass
class GeneticConfig(OptimizerConfig):
    """Schema of ``conf/optimizer/ga{1..4}.yaml``: one GA is one choice of operators."""

    plugin: str = "genetic"
    name: str = "ga4"
    pop_size: int = 20
    #: Shorthand for ``budget.evaluations = pop_size x generations``; null: the budget decides.
    generations: int | None = None
    #: How parents are paired: ``roulette`` (fitness-proportional, with replacement),
    #: ``random_pairs`` (two different individuals per pair, pairs drawn independently) or
    #: ``random`` (pymoo's: a random permutation, every individual a parent once).
    selection: str = "roulette"
    crossover: CrossoverConfig = field(default_factory=CrossoverConfig)
    #: ``elitist``: the best ``pop_size`` of parents and children survive; ``generational``:
    #: the children replace the parents.
    survival: str = "elitist"
    mutation: MutationConfig = field(default_factory=MutationConfig)
    #: ``none`` keeps clones (paper), ``pymoo`` re-mates them away, ``mutate`` re-mutates them.
    eliminate_duplicates: str = "none"


@dataclass
class BaselineConfig(OptimizerConfig):
    """Schema of the baseline optimisers; ``options`` go to the pymoo constructor unchanged."""

    plugin: str = "pymoo_ga"
    name: str = "ga"
    pop_size: int = 20
    #: Shorthand for ``budget.evaluations = pop_size x generations``; null: the budget decides.
    generations: int | None = None
    options: dict[str, Any] = field(default_factory=dict)


def _node(cfg: Any) -> DictConfig:
    return cfg if isinstance(cfg, DictConfig) else OmegaConf.create(cfg)


def _require(ok: bool, key: str, value: Any, allowed: str) -> None:
    if not ok:
        raise ValueError(f"optimizer.{key}={value!r} is out of range; allowed: {allowed}")


def _choice(cfg: DictConfig, key: str, allowed: tuple[str, ...]) -> None:
    value = OmegaConf.select(cfg, key)
    _require(value in allowed, key, value, ", ".join(allowed))


def _fraction(cfg: DictConfig, key: str) -> None:
    value = OmegaConf.select(cfg, key)
    ok = isinstance(value, (int, float)) and 0.0 <= value <= 1.0
    _require(ok, key, value, "a number in [0, 1]")


def check_optimizer_config(cfg: Any) -> None:
    """Raise ValueError naming the key and its allowed values if ``cfg`` cannot be run.

    Accepts a DictConfig, a dict or a schema dataclass. Hydra checks types; this checks ranges.
    """
    node = _node(cfg)
    plugin = node.get("plugin")
    plugins = ("genetic", *BASELINES)
    _require(plugin in plugins, "plugin", plugin, ", ".join(plugins))
    pop_size, generations = node.get("pop_size"), node.get("generations")
    _require(isinstance(pop_size, int) and pop_size >= 2, "pop_size", pop_size, "an integer >= 2")
    _require(
        generations is None or (isinstance(generations, int) and generations >= 1),
        "generations",
        generations,
        "an integer >= 1, or null (budget.evaluations decides)",
    )
    if plugin != "genetic":
        options = node.get("options")
        _require(isinstance(options, (DictConfig, dict)), "options", options, "a mapping")
        return
    _choice(node, "selection", SELECTIONS)
    _choice(node, "crossover.name", CROSSOVERS)
    _choice(node, "survival", SURVIVALS)
    _choice(node, "mutation.draw", DRAWS)
    _choice(node, "eliminate_duplicates", DUPLICATES)
    for key in ("crossover.prob", "crossover.swap_prob", "mutation.rate"):
        _fraction(node, key)
    for kind in GENE_KINDS:
        key = f"mutation.scale.{kind}"
        value = OmegaConf.select(node, key)
        ok = isinstance(value, (int, float)) and value >= 0.0
        _require(ok, key, value, "a number >= 0 (fraction of the bound width)")
