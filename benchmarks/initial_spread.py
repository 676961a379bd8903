"""How hard the comparison is: generation 1's fitness for each initial spread.

For each ``gait.init`` setting, draws the initial population of 20 for seeds 0-4
exactly as a run does (without the reference itself) and prints the Eq. 3 fitness
distribution, how many individuals reach 170 cm and how many fall. Eq. 3 saturates
near 1 at 170 cm, so a spread whose generation 1 already reaches the goal leaves the
optimisers nothing to show.

    python benchmarks/initial_spread.py [--seeds 5] [--workers 2]
"""

import argparse

import numpy as np

from gaitbench import plugins
from gaitbench.config import compose

SPREADS = [
    ["gait.init.sigma=0.02"],
    ["gait.init.sigma=0.05"],
    ["gait.init.sigma=0.10"],
    ["gait.init.sigma=0.20"],
    ["gait.init.kind=uniform"],
]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    cfg = compose(["evaluator=process", f"evaluator.workers={args.workers}"])
    evaluator = plugins.get("evaluator", "process")(cfg)
    print(
        f"{'initial spread':28s} {'best (mean over seeds)':>22s} {'median':>7s} "
        f"{'reach 170 cm':>12s} {'fall':>6s}"
    )
    try:
        for overrides in SPREADS:
            spread = compose([*overrides, "gait.init.include_reference=false"])
            gait = plugins.get("gait_model", spread.gait.plugin)(spread.gait)
            best, fitness, goals, falls = [], [], 0, 0
            for seed in range(args.seeds):
                population = gait.initial_population(20, np.random.default_rng(seed))
                evaluations = evaluator.evaluate(population)
                values = [e.fitness for e in evaluations]
                best.append(max(values))
                fitness += values
                goals += sum(e.termination == "goal" for e in evaluations)
                falls += sum(e.termination == "fell" for e in evaluations)
            n = 20 * args.seeds
            print(
                f"{' '.join(overrides):28s} {np.mean(best):10.3f} ± {np.std(best, ddof=1):.3f}"
                f"{' ':6s} {np.median(fitness):7.3f} {goals:5d}/{n:<6d} {falls:3d}/{n}"
            )
    finally:
        evaluator.close()


if __name__ == "__main__":
    main()
