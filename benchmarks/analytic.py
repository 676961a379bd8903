"""Final best values of every optimiser on 87-D Sphere and Rastrigin, same budget for all.

A sanity check of the optimiser plugins without simulation: pymoo's Sphere and Rastrigin with
their domains mapped onto gait-like gene bounds, the shared initial population drawn uniformly
per seed (common random numbers), each optimiser driven by ask/tell as the core drives it.

    python benchmarks/analytic.py [--seeds 5] [--budgets 20x10 20x50]

Values are pymoo's objective (lower is better; both optima are 0), mean ± sd over seeds.
"""

from __future__ import annotations

import argparse
import os

# One BLAS thread: CMA-ES's 87×87 eigendecompositions are ~100× slower with thread contention
# on a 2-core machine, and nothing else here benefits from threads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import gaitbench_plugins.genetic as genetic  # noqa: E402
import numpy as np  # noqa: E402 (after the BLAS thread setting, which must precede numpy)
from gaitbench_plugins.genetic.algorithms import run_ask_tell  # noqa: E402
from omegaconf import OmegaConf  # noqa: E402
from pymoo.core.problem import Problem  # noqa: E402
from pymoo.problems.single import Rastrigin, Sphere  # noqa: E402

from gaitbench.genome import GeneLayout  # noqa: E402

CONF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "conf", "optimizer")
OPTIMIZERS = ("ga1", "ga2", "ga3", "ga4", "ga", "de", "pso", "cmaes", "random")
N_VAR = 87


def gene_layout() -> GeneLayout:
    """15 polynomial genes, then A, B, C triples; bound widths per kind, as in the gait model."""
    kinds = (["poly"] * 15 + ["A", "B", "C"] * N_VAR)[:N_VAR]
    planes = ["sagittal"] * (N_VAR // 2) + ["frontal"] * (N_VAR - N_VAR // 2)
    widths = {"poly": 0.2, "A": 0.2, "B": 5.0, "C": 0.6}
    lower = np.random.default_rng(7).uniform(-1.0, 1.0, N_VAR)
    upper = lower + np.array([widths[kind] for kind in kinds])
    names = tuple(f"gene{i}_{kind}" for i, kind in enumerate(kinds))
    return GeneLayout(names, tuple(planes), tuple(kinds), lower, upper)


def objective(name: str, layout: GeneLayout):
    """pymoo's benchmark with its domain mapped onto the gene bounds."""
    benchmark = {"sphere": Sphere, "rastrigin": Rastrigin}[name](n_var=layout.size)
    zl, zu = benchmark.bounds()

    def f(X: np.ndarray) -> np.ndarray:
        Z = zl + (X - layout.lower) / (layout.upper - layout.lower) * (zu - zl)
        return benchmark.evaluate(Z)[:, 0]

    return f


def config(name: str, pop_size: int, generations: int):
    raw = OmegaConf.load(os.path.join(CONF, f"{name}.yaml"))
    schema = raw.pop("defaults")[0]
    node = genetic.GeneticConfig if schema == "genetic_schema" else genetic.BaselineConfig
    cfg = OmegaConf.merge(OmegaConf.structured(node), raw)
    cfg.pop_size, cfg.generations = pop_size, generations
    return cfg


def initial_population(layout: GeneLayout, pop_size: int, seed: int) -> np.ndarray:
    """Uniform within the bounds (the paper's "created randomly"), shared by all optimisers."""
    rng = np.random.default_rng(1000 + seed)
    return rng.uniform(layout.lower, layout.upper, (pop_size, layout.size))


def best_value(name: str, benchmark: str, pop_size: int, generations: int, seed: int) -> float:
    layout = gene_layout()
    f = objective(benchmark, layout)
    initial = initial_population(layout, pop_size, seed)
    cfg = config(name, pop_size, generations)
    factory = genetic.make_genetic if cfg.plugin == "genetic" else genetic.make_baseline
    algorithm = factory(cfg, layout, initial, seed)
    problem = Problem(n_var=layout.size, n_obj=1, xl=layout.lower, xu=layout.upper)
    trace = run_ask_tell(algorithm, problem, lambda X: -f(X), pop_size * generations, seed)
    return -trace.best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--budgets", nargs="+", default=["20x10", "20x50"])
    args = parser.parse_args()
    budgets = [tuple(int(v) for v in budget.split("x")) for budget in args.budgets]
    for benchmark in ("sphere", "rastrigin"):
        layout = gene_layout()
        f = objective(benchmark, layout)
        initial = [
            f(initial_population(layout, budgets[0][0], seed)).min() for seed in range(args.seeds)
        ]
        header = " | ".join(f"{p}×{g} ({p * g} evals)" for p, g in budgets)
        print(
            f"\n{benchmark}, {N_VAR}-D, {args.seeds} seeds; initial best "
            f"{np.mean(initial):.2f} ± {np.std(initial):.2f} ({budgets[0][0]} uniform)"
        )
        print(f"| optimiser | {header} |")
        print("|---" * (len(budgets) + 1) + "|")
        for name in OPTIMIZERS:
            cells = []
            for pop_size, generations in budgets:
                values = [
                    best_value(name, benchmark, pop_size, generations, seed)
                    for seed in range(args.seeds)
                ]
                cells.append(f"{np.mean(values):.2f} ± {np.std(values):.2f}")
            print(f"| {name} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
