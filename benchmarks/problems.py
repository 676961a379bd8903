"""Calibrate the benchmark problems (conf/problem/): generation 1 and the null baseline.

For each problem, draws ``--draws`` chromosomes from its initial distribution (as a run's
generation 1 is drawn: ``gait.initial_population(n, default_rng(seed))``, 20 per seed) and
simulates each once. It prints generation 1's fitness distribution, and per target the share
``p`` of draws that reach it. ``optimizer=resample`` spends its budget ``B`` on independent
draws from that same distribution, so its success rate at the budget is ``1 - (1 - p)^B``
(with a 95 % Clopper-Pearson interval on ``p`` carried through). A problem whose null
baseline reaches the final target almost surely is too easy to separate optimisers.

    python benchmarks/problems.py [--problems paper uniform wide speed] [--draws 200]
                                  [--sim drake|mujoco] [--workers 2]
"""

import argparse
import time

import numpy as np
from scipy.stats import binomtest

from gaitbench import plugins
from gaitbench.config import compose
from gaitbench.run import evaluation_budget


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--problems", nargs="+", default=["paper", "uniform", "wide", "speed"])
    parser.add_argument("--draws", type=int, default=200)
    parser.add_argument("--sim", default="drake")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    for problem in args.problems:
        cfg = compose(
            [
                f"problem={problem}",
                f"sim={args.sim}",
                "evaluator=process",
                f"evaluator.workers={args.workers}",
            ]
        )
        gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
        evaluator = plugins.get("evaluator", cfg.evaluator.plugin)(cfg)
        started = time.perf_counter()
        try:
            seeds = range(int(np.ceil(args.draws / 20)))
            population = np.vstack(
                [gait.initial_population(20, np.random.default_rng(seed)) for seed in seeds]
            )[: args.draws]
            evaluations = evaluator.evaluate(population)
        finally:
            evaluator.close()
        wall = time.perf_counter() - started
        fitness = np.array([e.fitness for e in evaluations])
        endings = {
            kind: sum(e.termination == kind for e in evaluations)
            for kind in ("goal", "timeout", "fell", "failed")
        }
        budget = evaluation_budget(cfg)
        print(
            f"\n## problem={problem} (sim={args.sim}, {len(fitness)} draws, budget {budget}, "
            f"{wall:.0f} s)"
        )
        print(
            f"generation 1: median {np.median(fitness):.3f}, 90th pct "
            f"{np.quantile(fitness, 0.9):.3f}, max {fitness.max():.3f}; "
            + ", ".join(f"{kind} {count}" for kind, count in endings.items())
        )
        print("| target | draws reaching it | p | null success at the budget (95 % CI) |")
        print("|---|---|---|---|")
        for target in cfg.problem.targets:
            hits = int((fitness >= target).sum())
            low, high = binomtest(hits, len(fitness)).proportion_ci(0.95, method="exact")
            p = hits / len(fitness)
            null = [1.0 - (1.0 - q) ** budget for q in (p, low, high)]
            print(
                f"| {target} | {hits}/{len(fitness)} | {p:.3f} | "
                f"{null[0]:.2f} ({null[1]:.2f}–{null[2]:.2f}) |"
            )


if __name__ == "__main__":
    main()
